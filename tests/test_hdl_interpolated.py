"""Interpolated half and light vectors in the RTL (the paper's future work), bit for bit.

The interpolation stage alone against ``gbump.model.spec.fragment.interpolate_vector``
on corners and rounding ties; the whole pipeline through the pysim engine
against ``fragment_stage_fixed`` for H only, L only and both, with stalls;
the documented latency and one light per clock; the port description and the
packing of the new fields; lint and synthesis; and a Verilator co-simulation
of the teapot scene with both vectors interpolated.
"""

import json
import re

import numpy as np
import pytest
from amaranth.back import rtlil
from amaranth.hdl import Cat, signed, unsigned

from gbump.__main__ import main
from gbump.hdl import stages
from gbump.hdl.blend import BlendingUnit, blend_latency
from gbump.hdl.light_loop import LightLoop
from gbump.hdl.palette import BumpPalette
from gbump.hdl.power_table import PowerTable
from gbump.hdl.top import FragmentPipeline, fragment_latency
from gbump.hdl.verilog import LINT_WAIVERS, generate_verilog, port_description
from gbump.testbench.gates.verilog_checks import LATCH_CELLS, run_lint, run_synth
from gbump.model.spec import fragment as model
from gbump.model.config import EngineConfig
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.packing import unpack
from gbump.model.spec.record_fields import interpolated_vectors
from gbump.model.spec.records import FragmentStream
from gbump.testbench.simulation import pysim
from gbump.testbench.simulation.stimulus import random_stream

from hdl_testing import SMALL, code_stream, comb_eval

BOTH = {"half_vector": "interpolated", "light_vector": "interpolated"}

# Narrow widths make a one-code difference of an interpolated vector reach the colour.
NARROW = EngineConfig(n_lights=2, normal_bits=6, vector_bits=5, light_bits=5, intensity_frac_bits=6, power_addr_bits=3,
                      power_data_bits=5, color_bits=6, interp_frac_bits=8, normal_source="direct")

CONFIGS = {
    "half-palette": SMALL.replace(half_vector="interpolated"),
    "both-direct": SMALL.replace(normal_source="direct", **BOTH),
    "light-narrow-classic-skip": NARROW.replace(light_vector="interpolated", pipeline_order="texture-blend",
                                                skip_unperturbed=True),
    "both-narrow": NARROW.replace(**BOTH),
}

STAGE_CONFIGS = {
    "default": EngineConfig(**BOTH),
    "narrowest": EngineConfig(normal_bits=4, vector_bits=4, light_bits=4, intensity_frac_bits=4, power_data_bits=2,
                              interp_frac_bits=8, **BOTH),
    "widest": EngineConfig(normal_bits=18, vector_bits=18, light_bits=18, intensity_frac_bits=16, interp_frac_bits=24, **BOTH),
    "odd": EngineConfig(vector_bits=11, interp_frac_bits=13, **BOTH),
}


def check(stream, **run_args):
    result = pysim.run(stream, **run_args)
    expected = fragment_stage_fixed(stream)
    mismatch = np.flatnonzero(np.any(result.colors != expected, axis=1))
    assert mismatch.size == 0, f"{mismatch.size} colours differ, first at fragment {mismatch[:5]}"
    assert result.counters["colors_out"] == len(stream.fragments)
    return result


# --- the interpolation stage alone ---------------------------------------------------------------

def weight_cases(rng, frac_bits, count):
    """Weights at the vertices, on the edges' midpoints, at rounding ties, and at random."""
    one = 1 << frac_bits
    corners = [[one, 0, 0], [0, one, 0], [0, 0, one], [one // 2, one // 2, 0], [one // 2, one // 4, one // 4],
               [one - 1, 1, 0], [1, 1, one - 2]]
    cuts = np.sort(rng.integers(0, one + 1, (count, 2)), axis=1)
    random = np.stack([cuts[:, 0], cuts[:, 1] - cuts[:, 0], one - cuts[:, 1]], axis=1)
    return np.concatenate([np.array(corners * 24), random])


@pytest.mark.parametrize("name", sorted(STAGE_CONFIGS))
def test_interpolate_vector_matches_the_model(name):
    cfg = STAGE_CONFIGS[name]
    rng = np.random.default_rng(40)
    vb, ifb = cfg.vector_bits, cfg.interp_frac_bits
    weights = weight_cases(rng, ifb, 300)
    count = len(weights)
    lo, hi = -(1 << (vb - 1)), (1 << (vb - 1)) - 1
    codes = np.array([lo, lo + 1, -1, 0, 1, hi - 1, hi])
    vertices = np.where(rng.random((3, 3, count)) < 0.5, rng.choice(codes, (3, 3, count)),
                        rng.integers(lo, hi + 1, (3, 3, count)))
    vertices[:, :, :8] = lo  # the extremes of the products' widths
    vertices[:, :, 8:16] = hi
    inputs = {f"v{j}{c}": signed(vb) for j in range(3) for c in range(3)}
    inputs.update({f"w{j}": unsigned(ifb + 1) for j in range(3)})
    columns = {f"v{j}{c}": vertices[j, c] for j in range(3) for c in range(3)}
    columns.update({f"w{j}": weights[:, j] for j in range(3)})

    def build(x):
        out = stages.interpolate_vector(cfg, [[x[f"v{j}{c}"] for c in range(3)] for j in range(3)],
                                        [x[f"w{j}"] for j in range(3)])
        return {f"c{c}": out[c * vb:(c + 1) * vb].as_signed() for c in range(3)}

    got = comb_eval(build, inputs, columns)
    expected = model.interpolate_vector(cfg, vertices, weights.T)
    for c in range(3):
        assert np.array_equal(got[f"c{c}"], expected[c]), c
    # Ties were met, below zero as well: the rounding direction is tested, not only the sum.
    total = np.einsum("jcn,nj->cn", vertices, weights)
    tie = (total & ((1 << ifb) - 1)) == 1 << (ifb - 1)
    assert np.any(tie & (total < 0)) and np.any(tie & (total > 0))


# --- the whole pipeline ----------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_quantized_random_stream_with_stalls(name):
    cfg = CONFIGS[name]
    stream, _ = random_stream(cfg, 90, 5, seed=41)
    result = check(stream, stall_seed=6, stall_prob=0.3)
    assert result.counters["input_stall_cycles"] > 0 and result.counters["output_stall_cycles"] > 0


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_code_corners_and_rounding_ties_with_stalls(name):
    cfg = CONFIGS[name]
    stream = code_stream(cfg, seed=42, triangles=5, per_triangle=[7, 1, 12, 4, 6], extreme=True, tables=2)
    check(stream, stall_seed=7, stall_prob=0.35)


def test_the_streams_depend_on_the_weights_and_on_the_rounding(monkeypatch):
    # The pipeline tests above can fail: the code stream's colours change if the weights are
    # ignored, and an RTL that truncates instead of rounding is caught on it.
    cfg = CONFIGS["both-narrow"]
    stream = code_stream(cfg, seed=42, triangles=5, per_triangle=[7, 1, 12, 4, 6], extreme=True, tables=2)
    frozen = stream.fragments.copy()
    frozen["bary"] = (1 << cfg.interp_frac_bits, 0, 0)
    at_vertex = fragment_stage_fixed(FragmentStream(cfg, stream.triangles, frozen, stream.power_tables))
    assert np.count_nonzero(np.any(at_vertex != fragment_stage_fixed(stream), axis=1)) > len(frozen) // 4

    def truncating(cfg, vertices, weights):
        ifb, vb = cfg.interp_frac_bits, cfg.vector_bits
        return Cat(*((vertices[0][c] * weights[0] + vertices[1][c] * weights[1] + vertices[2][c] * weights[2])
                     .shift_right(ifb)[:vb] for c in range(3)))

    monkeypatch.setattr(stages, "interpolate_vector", truncating)
    with pytest.raises(AssertionError, match="colours differ"):
        check(stream)


def test_one_light_per_clock_and_the_documented_latency():
    cfg = SMALL.replace(**BOTH)
    patterns = np.arange(16)
    per_triangle = 3
    stream = code_stream(cfg, seed=43, triangles=16, per_triangle=per_triangle, enables=patterns, tables=1)
    result = check(stream)
    lights = np.array([bin(int(p)).count("1") for p in patterns])
    busy = int(np.sum(np.maximum(lights, 1)) * per_triangle)
    # The interpolation is one register stage in front of the blending unit's four.
    assert fragment_latency(cfg) == fragment_latency(SMALL) + 1 == 7
    assert blend_latency(cfg) == blend_latency(SMALL) + 1 == 5
    # Both tables loaded side by side, then one op per cycle with no bubble, then the latency.
    assert result.counters["load_cycles"] == cfg.power_entries
    assert result.cycles == cfg.power_entries + busy + fragment_latency(cfg)
    assert port_description(cfg)["timing"]["latency_one_light"] == fragment_latency(cfg)


@pytest.mark.parametrize("block", [FragmentPipeline, LightLoop, BlendingUnit, PowerTable, BumpPalette],
                         ids=lambda b: b.__name__)
@pytest.mark.parametrize("vectors", ["half", "light", "both"])
def test_every_block_elaborates_with_interpolated_vectors(block, vectors):
    changes = BOTH if vectors == "both" else {f"{vectors}_vector": "interpolated"}
    cfg = SMALL.replace(**changes)
    assert set(interpolated_vectors(cfg)) == ({"half", "light"} if vectors == "both" else {vectors})
    assert "module" in rtlil.convert(block(cfg))


# --- ports, packing, Verilog ---------------------------------------------------------------------

def fields_of(doc, port):
    return {f["name"]: f for p in doc["ports"] if p["name"] == port for f in p["fields"]}


def test_ports_json_carries_vertex_vectors_and_weights():
    cfg = SMALL.replace(half_vector="interpolated")
    doc = port_description(cfg)
    state, frag = fields_of(doc, "state__payload"), fields_of(doc, "frag__payload")
    assert {f"lights[3].half_vertex[{j}][{c}]" for j in range(3) for c in range(3)} <= set(state)
    corner = state["lights[3].half_vertex[2][2]"]
    assert corner["width"] == cfg.vector_bits and corner["signed"]
    assert "lights[0].light[2]" in state and not any(name.startswith("lights[0].half[") for name in state)
    assert not any("light_vertex" in name for name in state)
    for j in range(3):
        assert frag[f"bary[{j}]"]["width"] == cfg.interp_frac_bits + 1 and not frag[f"bary[{j}]"]["signed"]
    width = next(p["width"] for p in doc["ports"] if p["name"] == "frag__payload")
    assert frag["end"]["offset"] == width - 1
    assert frag["bary[2]"]["offset"] + frag["bary[2]"]["width"] == frag["end"]["offset"]


def test_a_vector_of_an_absent_unit_is_not_interpolated():
    # No diffuse unit: the interpolated L is never used, so neither it nor the weights are ports.
    cfg = EngineConfig(n_lights=2, diffuse_unit=False, light_vector="interpolated", normal_source="direct",
                       power_addr_bits=4)
    doc = port_description(cfg)
    assert not any(name.startswith(("lights[0].light", "bary")) for name in {**fields_of(doc, "state__payload"),
                                                                               **fields_of(doc, "frag__payload")})
    assert fragment_latency(cfg) == fragment_latency(cfg.replace(light_vector="constant"))
    stream, _ = random_stream(cfg, 40, 3, seed=44)
    check(stream)


def test_the_packing_places_every_vertex_vector_and_weight():
    cfg = CONFIGS["both-direct"]
    stream = code_stream(cfg, seed=45, triangles=4, per_triangle=3)
    plan, packed = pysim.prepare(stream)
    state = unpack("bump_state", cfg, packed.state)
    sent = stream.triangles[plan.state_rows]
    for name in ("light_vertex", "half_vertex"):
        assert np.array_equal(state[name], sent[name])
    frag = unpack("fragment", cfg, packed.frag)
    assert np.array_equal(frag["bary"], stream.fragments["bary"])


def test_lint_of_the_default_widths_interpolated_is_clean(tmp_path):
    verilog_path, _ = generate_verilog(EngineConfig(**BOTH), tmp_path)
    assert run_lint(verilog_path).ok
    assert set(run_lint(verilog_path, waivers=()).warnings) == set(LINT_WAIVERS)


def test_synthesis_of_an_interpolated_configuration_leaves_no_latch(tmp_path):
    # Narrow widths: the same structure (eighteen interpolation products) in a fifth of the time.
    cfg = EngineConfig(n_lights=1, normal_source="direct", power_addr_bits=4, vector_bits=8, interp_frac_bits=8,
                       normal_bits=8, color_bits=6, intensity_frac_bits=8, power_data_bits=6, **BOTH)
    verilog_path, _ = generate_verilog(cfg, tmp_path)
    result = run_synth(verilog_path)
    assert result.ok, result.output[-3000:]
    assert result.cells["total"] > 1000
    assert not any(re.fullmatch(pattern.replace("$", r"\$").replace("*", ".*"), name)
                   for pattern in LATCH_CELLS for name in result.cells)


# --- co-simulation ---------------------------------------------------------------------------------

def test_verilator_cosim_of_the_teapot_with_interpolated_vectors(tmp_path, capsys):
    # Two light slots: the scene's two distant lights, both reacting to the bump map.
    config = tmp_path / "interpolated.toml"
    EngineConfig(n_lights=2, **BOTH).save(config)
    status = main(["cosim", "teapot-mexican-hat", "--config", str(config), "--engine", "verilator",
                   "--size", "64x48", "--stall", "0.1", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert status == 0 and report["equal"], report["mismatches"][:3]
    assert report["fragments"] > 500 and report["mismatch_count"] == 0
