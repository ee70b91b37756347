"""The whole RTL fragment pipeline against ``fragment_stage_fixed``, bit for bit, through the pysim engine."""

import numpy as np
import pytest
from amaranth.sim import Simulator

from gbump.hdl.top import FragmentPipeline, fragment_latency
from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.quantize import quantize_stream
from gbump.testbench.simulation import pysim
from gbump.testbench.simulation.stalls import StallPattern
from gbump.testbench.simulation.stimulus import random_float_stream, random_stream

from hdl_testing import SMALL, code_stream, send, simulate

CONFIGS = {
    "small-palette": SMALL,
    "direct": SMALL.replace(normal_source="direct"),
    "minimal": EngineConfig(n_lights=1, specular_unit=False, normal_source="direct"),
    "specular-classic-skip": EngineConfig(n_lights=3, diffuse_unit=False, normal_source="direct",
                                          pipeline_order="texture-blend", skip_unperturbed=True,
                                          power_addr_bits=5),
    "palette-skip": SMALL.replace(skip_unperturbed=True, n_lights=2, color_bits=6, power_data_bits=7),
    "interpolated-power": SMALL.replace(power_interp="linear", power_weight_bits=5),
    "log-power": SMALL.replace(normal_source="direct", power_addressing="log", power_interp="linear", n_lights=2),
}


def check(stream, **run_args):
    result = pysim.run(stream, **run_args)
    expected = fragment_stage_fixed(stream)
    assert result.colors.shape == expected.shape
    mismatch = np.flatnonzero(np.any(result.colors != expected, axis=1))
    assert mismatch.size == 0, f"{mismatch.size} colours differ, first at fragment {mismatch[:5]}"
    assert result.counters["colors_out"] == len(stream.fragments)
    return result


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_quantized_random_stream(name):
    cfg = CONFIGS[name]
    stream, _ = random_stream(cfg, 120, 6, seed=21)
    check(stream)


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_code_corners_with_stalls_on_both_sides(name):
    cfg = CONFIGS[name]
    stream = code_stream(cfg, seed=22, triangles=6, per_triangle=[5, 1, 9, 3, 6, 2], extreme=True,
                         tables=3, palettes=2)
    result = check(stream, stall_seed=5, stall_prob=0.35)
    assert result.counters["input_stall_cycles"] > 0 and result.counters["output_stall_cycles"] > 0


def test_saturation_corners_are_reached():
    cfg = SMALL.replace(normal_source="direct")
    stream = code_stream(cfg, seed=23, triangles=4, per_triangle=40, extreme=True)
    stats = {}
    fragment_stage_fixed(stream, stats)
    for event in ("diffuse_clamp_zero", "diffuse_clamp_one", "specular_clamp_zero", "power_addr_clamp",
                  "diffuse_saturate", "final_saturate"):
        assert stats[event] > 0, event
    assert np.any(stream.fragments["normal"] == -cfg.normal_one)
    check(stream, stall_seed=1, stall_prob=0.2)


@pytest.mark.parametrize("source", ["direct", "palette"])
def test_every_enable_pattern_costs_one_cycle_per_enabled_light(source):
    cfg = SMALL.replace(normal_source=source)
    patterns = np.arange(16)
    per_triangle = 4
    stream = code_stream(cfg, seed=24, triangles=16, per_triangle=per_triangle, enables=patterns, tables=1)
    result = check(stream)
    lights = np.array([bin(int(p)).count("1") for p in patterns])
    busy = int(np.sum(np.maximum(lights, 1)) * per_triangle)
    counters = result.counters
    assert np.bincount(np.repeat(lights, per_triangle), minlength=5).tolist() == [4, 16, 24, 16, 4]
    # One load of both tables side by side (no wait: the pipeline is idle), then one op
    # per cycle without a bubble between fragments or triangles, then the latency.
    assert counters["load_cycles"] == cfg.power_entries == cfg.palette_entries
    assert counters["load_wait_cycles"] == 0
    assert result.cycles == cfg.power_entries + busy + fragment_latency(cfg)


def test_power_table_and_palette_reloads_between_triangles():
    cfg = SMALL
    stream = code_stream(cfg, seed=25, triangles=8, per_triangle=[3, 4, 2, 5, 1, 3, 2, 4], tables=3, palettes=3)
    stream.triangles["power_table"] = [0, 1, 1, 2, 0, 0, 2, 1]
    stream.triangles["palette"] = [0, 0, 1, 2, 2, 0, 1, 1]
    result = check(stream, stall_seed=9, stall_prob=0.2)
    assert result.counters["power_reloads"] == 6
    assert result.counters["palette_reloads"] == 5
    assert result.counters["load_wait_cycles"] > 0


def test_quantized_stream_through_model_quantize():
    cfg = SMALL.replace(normal_source="direct", n_lights=2)
    float_stream = random_float_stream(cfg, 80, 4, seed=26, color_max=1.0)
    # Colours with k folded in, anywhere in [0, 1]: halfway codes and black ones too.
    for name in ("diffuse_color", "specular_color"):
        if name in float_stream.triangles.dtype.names:
            float_stream.triangles[name] *= np.linspace(0.0, 1.0, 8).reshape(4, 2, 1)
    check(quantize_stream(float_stream), stall_seed=2, stall_prob=0.1)


def test_explicit_stall_patterns_and_a_fully_stalled_output():
    cfg = CONFIGS["minimal"]
    stream = code_stream(cfg, seed=27, triangles=3, per_triangle=6)
    calm = check(stream)
    stalled = check(stream, stalls=StallPattern(seed=4, input_probability=0.0, output_probability=0.9))
    assert stalled.cycles > calm.cycles + 20
    assert stalled.counters["input_wait_cycles"] > 0


def test_codes_that_do_not_fit_the_ports_are_rejected():
    cfg = CONFIGS["direct"]
    stream = code_stream(cfg, seed=28, triangles=2, per_triangle=2)
    stream.triangles["diffuse_color"][1, 0, 1] = 1 << cfg.color_bits
    with pytest.raises(GbumpError, match=r"bump state 1: field lights\[0\]\.diffuse_color\[1\] = "):
        pysim.run(stream)
    stream = code_stream(cfg, seed=28, triangles=2, per_triangle=2)
    stream.triangles["enable"][0] = 1 << cfg.n_lights
    with pytest.raises(GbumpError, match="enable"):
        pysim.run(stream)


def test_reset_in_the_middle_returns_to_idle_and_restarts_cleanly():
    cfg = SMALL
    stream = code_stream(cfg, seed=29, triangles=5, per_triangle=[6, 3, 7, 2, 5], tables=2, palettes=2)
    dut = FragmentPipeline(cfg)
    bench = pysim.Bench(dut)
    driver = pysim.PysimDriver(dut)
    plan, packed = driver.prepare(stream)
    stalls = StallPattern(seed=3, input_probability=0.2, output_probability=0.3)
    out = {}

    async def testbench(ctx):
        partial, _ = await driver.drive(ctx, plan, packed, stalls, stop_after=60)
        assert 0 < len(partial) < len(stream.fragments)
        assert not ctx.get(dut.idle)
        ctx.set(bench.domain.rst, 1)
        for _ in range(2):
            await ctx.tick()  # a plain await: `repeat` would raise DomainReset
        ctx.set(bench.domain.rst, 0)
        for port in (dut.frag, dut.state):
            ctx.set(port.valid, 0)
            ctx.set(port.payload.as_value(), 0)
        assert ctx.get(dut.idle) and not ctx.get(dut.color.valid)
        assert ctx.get(dut.frag.ready) and not ctx.get(dut.state.ready)
        out["colors"], out["counters"] = await driver.drive(ctx, plan, packed, stalls)

    sim = Simulator(bench)
    sim.add_clock(1e-8)
    sim.add_testbench(testbench)
    sim.run()
    colours = packed.colors_from_ints(out["colors"])
    assert np.array_equal(colours, fragment_stage_fixed(stream))


def test_idle_waits_for_every_colour_and_a_late_state_holds_its_fragment():
    cfg = CONFIGS["minimal"]
    stream = code_stream(cfg, seed=30, triangles=3, per_triangle=[4, 2, 3])
    plan, packed = pysim.prepare(stream)
    payloads = pysim._Payloads(packed, plan)
    dut = FragmentPipeline(cfg)
    out = {}

    async def states_in(ctx):
        for _ in range(30):
            await ctx.tick()
        await send(ctx, dut.state, payloads.state)

    async def frags_in(ctx):
        await send(ctx, dut.frag, payloads.frag)

    async def colours_out(ctx):
        ctx.set(dut.color.ready, 0)
        for cycle in range(100):
            await ctx.tick()
            assert ctx.get(dut.idle) == (cycle < 30), cycle
        out["colors"] = []
        ctx.set(dut.color.ready, 1)
        while len(out["colors"]) < len(payloads.frag):
            _, _, valid, payload, idle = await ctx.tick().sample(
                dut.color.valid, dut.color.payload.as_value(), dut.idle)
            assert not idle, "idle while a colour is still to be taken"
            if valid:
                out["colors"].append(payload)
        assert ctx.get(dut.idle)

    simulate(dut, states_in, frags_in, colours_out)
    assert np.array_equal(packed.colors_from_ints(out["colors"]), fragment_stage_fixed(stream))
