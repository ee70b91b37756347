"""Functional coverage: the paper scenes and the stress streams reach every bin."""

import pytest

from cosim_testing import verilator
from gbump.model.scene.builtin import BUILTIN_SCENES
from gbump.model.scene.description import load_scene
from gbump.testbench.simulation.cosim import cosim_scene, cosim_stream
from gbump.testbench.simulation.coverage import coverage_bins, merge, missing
from gbump.testbench.simulation.stalls import StallPattern
from gbump.testbench.simulation.stress import stress_stream

PAPER_SCENES = [name for name in BUILTIN_SCENES if name != "bench-torus"]


def stress_reports(engine, seeds):
    reports = []
    for seed in seeds:
        report = cosim_stream(engine, stress_stream(engine.cfg, 2500, 40, seed=seed), StallPattern(seed, 0.2, 0.2))
        assert report.equal, report.mismatches
        reports.append(report.coverage)
    return reports


def test_paper_scenes_and_stress_streams_reach_every_bin_of_the_default_engine():
    engine = verilator("default")
    scenes = []
    for name in PAPER_SCENES:
        report = cosim_scene(load_scene(name), engine.cfg, (48, 36), engine, StallPattern(1, 0.1, 0.1))
        assert report.equal, (name, report.mismatches)
        scenes.append(report.coverage)
    total = merge(*scenes, *stress_reports(engine, [1, 2]))
    assert list(total) == coverage_bins(engine.cfg)
    assert missing(total) == []


def test_stress_streams_reach_every_bin_of_the_minimal_engine():
    # One light slot: the paper scenes (two bump lights and more) do not fit it.
    engine = verilator("minimal")
    total = merge(*stress_reports(engine, [1, 2]))
    assert "skipped_unperturbed" in total and "power_table_reloads" not in total
    assert missing(total) == []


def test_bins_follow_the_configuration():
    engine = verilator("default")
    bins = coverage_bins(engine.cfg)
    assert bins[:5] == [f"lights_used_{k}" for k in range(5)]
    assert "palette_reloads" in bins and "skipped_unperturbed" not in bins
    quiet = cosim_stream(engine, stress_stream(engine.cfg, 300, 2, seed=5))
    assert missing(quiet.coverage) != [], "one tiny run without stalls cannot reach every bin"
    for name in ("input_stall_cycles", "output_stall_cycles", "power_table_reloads"):
        assert quiet.coverage[name] == 0


@pytest.mark.parametrize("field", ["lights_used_0", "lights_used_1"])
def test_a_bin_counts_what_it_names(field):
    engine = verilator("default")
    stream = stress_stream(engine.cfg, 500, 20, seed=6)
    stream.triangles["enable"] = 0 if field == "lights_used_0" else 1
    expected = len(stream.fragments)
    report = cosim_stream(engine, stream)
    assert report.equal
    assert report.coverage[field] == expected
