"""The per-fragment switch-off of the blending units (section 4.2, ``unit_switch``).

Model against RTL bit for bit with the switch in use (pysim on short streams
with stalls, tb.v in Icarus, the cocotb kit on Icarus, Verilator on a frame
of Figure 10), the cost of a fragment that switches every unit off (one
cycle, as one without a light) and of one that switches one unit off (its
lights, as the other unit needs them), the switch's absence when the
configuration lacks it, and the smallest engine for a stream (fixed against
float within the stage's bound: tests/test_fragment_bounds.py).
"""

import shutil
import subprocess

import numpy as np
import pytest

from gbump.hdl.top import fragment_latency
from gbump.hdl.verilog import MODULE_NAME
from gbump.model.config import EngineConfig
from gbump.model.gallery.figures import FIGURE_SCENES, units_on
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import build_frame, render_frame
from gbump.model.pipeline.visible import render_visible
from gbump.model.scene.description import load_scene
from gbump.model.skip.needs import repack_stream, scene_config
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.record_fields import field_axes
from gbump.model.spec.records import FragmentStream, fragment_dtype, triangle_dtype
from gbump.testbench.cocotb.engine import CocotbEngine
from gbump.testbench.export.units import light_ops
from gbump.testbench.export.vectors import export_vectors
from gbump.testbench.simulation import pysim
from gbump.testbench.simulation.cosim import cosim_scene
from gbump.testbench.simulation.verilator.engine import VerilatorEngine
from gbump.testbench.simulation.stalls import StallPattern
from gbump.testbench.simulation.stimulus import random_stream

from hdl_testing import SMALL, code_stream

needs_icarus = pytest.mark.skipif(shutil.which("iverilog") is None,
                                  reason="Icarus Verilog is not installed (apt-get install iverilog)")
SWITCH = SMALL.replace(unit_switch=True)
CONFIGS = {
    "palette": SWITCH,
    "direct-interpolated": SWITCH.replace(normal_source="direct", half_vector="interpolated", n_lights=2),
    "specular-only-skip": SWITCH.replace(diffuse_unit=False, skip_unperturbed=True, n_lights=3,
                                         pipeline_order="texture-blend"),
    "diffuse-only": SWITCH.replace(specular_unit=False, normal_source="direct", n_lights=2),
}


def check(stream, **run_args):
    result = pysim.run(stream, **run_args)
    assert np.array_equal(result.colors, fragment_stage_fixed(stream))
    return result


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_the_rtl_switches_the_units_off_as_the_model_does(name):
    cfg = CONFIGS[name]
    stream = code_stream(cfg, seed=31, triangles=6, per_triangle=[5, 1, 9, 3, 6, 2], extreme=True, tables=2)
    frags = stream.fragments
    for unit in ("diffuse", "specular"):
        if getattr(cfg, f"{unit}_unit"):
            assert 0 < np.count_nonzero(frags[f"{unit}_off"]) < len(frags)
    check(stream, stall_seed=3, stall_prob=0.3)


def test_a_unit_switched_off_everywhere_is_an_engine_without_it():
    stream, _ = random_stream(SWITCH, 200, 8, seed=32, color_max=1.0)
    stats = {}
    colours = fragment_stage_fixed(stream, stats)
    frags = stream.fragments
    assert stats["units_switched_off"] == np.count_nonzero(frags["diffuse_off"] & frags["specular_off"]) > 0
    assert not np.array_equal(colours, fragment_stage_fixed(_in_layout(stream, frags, SMALL)))
    for unit, other in (("diffuse", "specular"), ("specular", "diffuse")):
        switched = frags.copy()
        switched[f"{unit}_off"], switched[f"{other}_off"] = 1, 0
        without = SWITCH.replace(**{f"{unit}_unit": False})
        assert np.array_equal(fragment_stage_fixed(_in_layout(stream, switched, SWITCH)),
                              fragment_stage_fixed(_in_layout(stream, switched, without)))


def _in_layout(stream, frags, cfg):
    """``stream`` with fragments ``frags``, its records in ``cfg``'s layout (the fields it lacks dropped)."""
    def keep(records, dtype):
        out = np.zeros(len(records), dtype)
        for name in dtype.names:
            out[name] = records[name]
        return out

    return FragmentStream(cfg, keep(stream.triangles, triangle_dtype(cfg)), keep(frags, fragment_dtype(cfg)),
                          stream.power_tables, stream.palette)


@pytest.mark.parametrize("source", ["direct", "palette"])
def test_a_fragment_with_every_unit_off_costs_one_cycle(source):
    cfg = SWITCH.replace(normal_source=source)
    per_triangle = 4
    stream = code_stream(cfg, seed=33, triangles=16, per_triangle=per_triangle, enables=np.arange(16), tables=1)
    frags = stream.fragments
    both = frags["diffuse_off"].astype(bool) & frags["specular_off"].astype(bool)
    lights = np.array([bin(int(p)).count("1") for p in stream.triangles["enable"]])[frags["triangle"]]
    assert both.any() and (frags["diffuse_off"] != frags["specular_off"]).any()
    result = check(stream)
    # Every unit off: one cycle; one unit off: one per enabled light, as with none off.
    busy = int(np.where(both, 1, np.maximum(lights, 1)).sum())
    assert result.cycles == cfg.power_entries + busy + fragment_latency(cfg)


def test_without_the_option_no_record_carries_the_bits():
    for kind in ("fragment", "normal_fragment", "light_op"):
        assert not {"diffuse_off", "specular_off"} & set(field_axes(kind, EngineConfig()))
        assert {"diffuse_off", "specular_off"} <= set(field_axes(kind, EngineConfig(unit_switch=True)))
    assert "specular_off" not in field_axes("fragment", EngineConfig(unit_switch=True, specular_unit=False))


def test_the_unit_vectors_issue_one_op_for_a_fragment_with_every_unit_off():
    stream = code_stream(SWITCH, seed=34, triangles=5, per_triangle=6, enables=[15, 3, 0, 8, 15])
    frag_of, ops = light_ops(stream)
    frags = stream.fragments
    both = (frags["diffuse_off"] & frags["specular_off"]).astype(bool)
    lights = np.bitwise_count(stream.triangles["enable"][frags["triangle"]])
    assert np.array_equal(np.bincount(frag_of, minlength=len(frags)), np.where(both, 1, np.maximum(lights, 1)))
    assert np.array_equal(ops["specular_off"], frags["specular_off"][frag_of])


@pytest.fixture(scope="module")
def switch_stream():
    return code_stream(SWITCH, seed=35, triangles=6, per_triangle=[4, 1, 8, 2, 5, 3], extreme=True, tables=2,
                       palettes=2)


@needs_icarus
def test_the_exported_testbench_passes_in_icarus_with_the_switch(switch_stream, tmp_path):
    stalls = StallPattern(4, 0.3, 0.3)
    export_vectors(switch_stream, tmp_path, stalls, "a code stream with the unit switch")
    sim = tmp_path / "sim.vvp"
    subprocess.run(["iverilog", "-g2005", "-o", str(sim), "tb.v", f"{MODULE_NAME}.v"], cwd=tmp_path, check=True,
                   capture_output=True)
    output = subprocess.run(["vvp", "-n", str(sim)], cwd=tmp_path, check=True, capture_output=True, text=True).stdout
    assert f"PASS: {len(switch_stream.fragments)} fragments" in output, output
    cycles = pysim.run(switch_stream, stalls=stalls).counters["cycles"]
    assert f"cycles={cycles} " in output.replace("\n", " ") + " ", output


@needs_icarus
def test_the_cocotb_kit_drives_the_switch_bits(switch_stream):
    stalls = StallPattern(6, 0.3, 0.3)
    result = CocotbEngine(SWITCH, "icarus").run(switch_stream, stalls=stalls)
    assert np.array_equal(result.colors, fragment_stage_fixed(switch_stream))
    assert result.counters == pysim.run(switch_stream, stalls=stalls).counters


def test_a_frame_of_figure_10_on_verilator_with_and_without_the_switch_off():
    engine = VerilatorEngine(EngineConfig(unit_switch=True))
    scene = load_scene(FIGURE_SCENES / "backlit-bumps.toml")
    switched = cosim_scene(scene, engine.cfg, (40, 40), engine, StallPattern(2, 0.2, 0.2))
    plain = cosim_scene(units_on(scene), engine.cfg, (40, 40), engine)
    assert switched.equal and plain.equal, (switched.mismatches, plain.mismatches)
    assert switched.coverage["units_switched_off"] > 0.3 * switched.fragments
    # Every fragment that switches both units off saves its second light's cycle, and nothing else changes.
    unstalled = cosim_scene(scene, engine.cfg, (40, 40), engine)
    saved = plain.light_cycles - unstalled.light_cycles
    assert saved > 0 and plain.result.cycles - unstalled.result.cycles == saved


def test_the_smallest_engine_for_a_stream_keeps_the_switch_only_if_a_fragment_uses_it():
    stream = code_stream(SWITCH, seed=36, triangles=4, per_triangle=5, enables=[15] * 4)
    assert scene_config(SWITCH, stream).unit_switch
    for name in ("diffuse_off", "specular_off"):
        stream.fragments[name] = 0
    reduced = scene_config(SWITCH, stream)
    assert not reduced.unit_switch
    assert np.array_equal(fragment_stage_fixed(repack_stream(stream, reduced)), fragment_stage_fixed(stream))



def test_the_visible_render_carries_the_bits_as_the_whole_frame_does():
    prepared = prepare_scene(load_scene(FIGURE_SCENES / "backlit-bumps.toml"), EngineConfig(unit_switch=True))
    whole = render_frame(build_frame(prepared, size=(64, 48)), "fixed")
    assert whole.stats["stage"]["units_switched_off"] > 0
    for skip in (False, True):
        assert np.array_equal(render_visible(prepared, (64, 48), skip=skip).image, whole.image)
