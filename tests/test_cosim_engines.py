"""The two engines behind one interface: equal to the model, equal to each other, cycle for cycle."""

import numpy as np
import pytest

import gbump.testbench.simulation.verilator.engine as engine_module
from cosim_testing import DEFAULT, MINIMAL, verilator
from gbump.model.errors import GbumpError
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.records import FragmentStream
from gbump.testbench.simulation.protocol import COUNTERS, plan_stream
from gbump.testbench.simulation.pysim import PysimEngine
from gbump.testbench.simulation.stalls import StallPattern
from gbump.testbench.simulation.stress import stress_stream
from gbump.testbench.simulation.stimulus import random_stream
from gbump.testbench.simulation.verilator.build import build


@pytest.mark.parametrize("name", ["default", "minimal"])
@pytest.mark.parametrize("stalls", [StallPattern(), StallPattern(5, 0.3, 0.5)], ids=["no-stalls", "stalls"])
def test_verilator_equals_the_model(name, stalls):
    engine = verilator(name)
    stream = stress_stream(engine.cfg, 4000, 60, seed=11)
    result = engine.run(stream, stalls=stalls)
    assert np.array_equal(result.colors, fragment_stage_fixed(stream))
    c = result.counters
    assert set(c) == set(COUNTERS)
    assert c["fragments_in"] == c["colors_out"] == len(stream.fragments)
    assert c["states_in"] == len(plan_stream(stream).state_rows)
    assert (c["input_stall_cycles"] > 0) == (stalls.input_probability > 0)
    assert (c["output_stall_cycles"] > 0) == (stalls.output_probability > 0)


@pytest.mark.parametrize("name", ["default", "minimal"])
def test_both_engines_report_the_same_colours_cycles_and_counters(name):
    engine = verilator(name)
    cfg = engine.cfg
    stream = stress_stream(cfg, 160, 6, seed=3)
    stalls = StallPattern(9, 0.25, 0.35)
    fast = engine.run(stream, stalls=stalls)
    slow = PysimEngine(cfg).run(stream, stalls=stalls)
    assert np.array_equal(fast.colors, slow.colors)
    assert np.array_equal(fast.colors, fragment_stage_fixed(stream))
    assert fast.cycles == slow.cycles
    assert fast.counters == slow.counters
    assert (fast.engine, slow.engine) == ("verilator", "pysim")


def test_the_harness_raises_the_clock_through_the_scheduler_directly():
    # The Verilator this project installs names its scheduler as the harness expects: a
    # rising edge without the input-combinational region (both engines' cycles stay equal above).
    assert verilator("minimal").direct_schedule and verilator("default").direct_schedule


def test_the_harness_stall_hash_is_the_python_one():
    engine = verilator("minimal")
    for pattern in (StallPattern(0, 0.5, 0.1), StallPattern(2**63 + 12345, 0.07, 0.93), StallPattern(-3, 0.5, 0.5)):
        inputs, outputs = engine.stall_decisions(pattern, 3000)
        assert inputs.tolist() == [pattern.input_stalled(c) for c in range(3000)]
        assert outputs.tolist() == [pattern.output_stalled(c) for c in range(3000)]
        assert 0 < inputs.sum() < 3000


def test_stall_patterns_change_the_cycles_not_the_colours():
    engine = verilator("default")
    stream, _ = random_stream(DEFAULT, 2000, 30, seed=4)
    runs = [engine.run(stream, stall_seed=seed, stall_prob=0.3) for seed in (1, 1, 2)]
    assert runs[0].cycles == runs[1].cycles and runs[0].counters == runs[1].counters
    assert runs[0].cycles != runs[2].cycles
    assert all(np.array_equal(r.colors, runs[0].colors) for r in runs)
    assert engine.run(stream).cycles < runs[0].cycles


def test_tables_are_reloaded_when_the_selection_changes():
    stream = stress_stream(DEFAULT, 3000, 50, seed=8)
    plan = plan_stream(stream)
    sent = stream.triangles[plan.state_rows]
    changes = 1 + np.count_nonzero(np.diff(sent["power_table"]))
    assert plan.power_reloads == changes > 2
    assert plan.palette_reloads == 1 + np.count_nonzero(np.diff(sent["palette"])) > 2
    result = verilator("default").run(stream)
    assert result.counters["power_reloads"] == plan.power_reloads
    assert result.counters["palette_reloads"] == plan.palette_reloads
    # Swapping a power table's contents must change colours: the loads reach the RTL.
    swapped = FragmentStream(DEFAULT, stream.triangles, stream.fragments, stream.power_tables[::-1].copy(),
                             stream.palette)
    again = verilator("default").run(swapped)
    assert np.array_equal(again.colors, fragment_stage_fixed(swapped))
    assert not np.array_equal(again.colors, result.colors)


def test_a_second_build_comes_from_the_cache():
    first = verilator("minimal").build
    again = build(MINIMAL)
    assert again.cached and again.library == first.library
    assert first.directory.name.startswith(MINIMAL.digest())
    assert build(DEFAULT).directory != again.directory


def test_an_empty_stream_takes_no_cycle():
    engine = verilator("minimal")
    stream, _ = random_stream(MINIMAL, 0, 1, seed=0)
    result = engine.run(stream)
    assert result.cycles == 0 and result.colors.shape == (0, 3)


def test_a_stream_of_another_configuration_is_refused():
    stream, _ = random_stream(DEFAULT, 10, 2)
    with pytest.raises(ValueError, match="configuration"):
        verilator("minimal").run(stream)


@pytest.mark.parametrize("name", ["default", "minimal"])
def test_fragments_packed_in_small_pieces_behind_the_run_give_the_same_run(name, monkeypatch):
    engine = verilator(name)
    stream = stress_stream(engine.cfg, 3000, 40, seed=5)
    stalls = StallPattern(3, 0.2, 0.3)
    whole = engine.run(stream, stalls=stalls)
    # Pieces of 7 to 29 fragments: the run waits for the packer many times, in wall time only.
    monkeypatch.setattr(engine_module, "_FIRST_PIECE", 7)
    monkeypatch.setattr(engine_module, "_LARGEST_PIECE", 29)
    pieces = engine.run(stream, stalls=stalls)
    assert np.array_equal(pieces.colors, whole.colors) and np.array_equal(whole.colors, fragment_stage_fixed(stream))
    assert pieces.cycles == whole.cycles and pieces.counters == whole.counters


def test_a_fragment_that_does_not_fit_in_a_later_piece_is_named_by_its_index_in_the_stream(monkeypatch):
    engine = verilator("minimal")
    stream = stress_stream(engine.cfg, 500, 10, seed=2)
    stream.fragments["texel"][321, 1] = 256   # past the 8-bit texel field
    monkeypatch.setattr(engine_module, "_FIRST_PIECE", 16)
    monkeypatch.setattr(engine_module, "_LARGEST_PIECE", 64)
    with pytest.raises(GbumpError, match=r"^fragment 321: field texel\[1\] = 256 does not fit 8 unsigned bits$"):
        engine.run(stream)
    assert engine.run(stress_stream(engine.cfg, 50, 3, seed=2)).counters["colors_out"] == 50   # nothing left waiting


def test_installed_versions_are_those_importlib_metadata_reads():
    import importlib.metadata

    from gbump.testbench.simulation.verilator.build import installed_version

    for name in ("amaranth", "verilator", "numpy"):
        assert installed_version(name) == importlib.metadata.version(name)
    with pytest.raises(importlib.metadata.PackageNotFoundError):
        installed_version("no-such-distribution")
