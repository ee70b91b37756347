"""Each RTL block on its own: power table, palette stage, skid buffer, light loop, blending unit."""

import numpy as np
import pytest
from amaranth.hdl import Module

from gbump.hdl.blend import BlendingUnit
from gbump.hdl.layouts import color_layout
from gbump.hdl.light_loop import LightLoop
from gbump.hdl.palette import BumpPalette
from gbump.hdl.power_table import PowerTable
from gbump.hdl.skid_buffer import SkidBuffer
from gbump.model.spec import fragment as model
from gbump.model.config import EngineConfig
from gbump.model.spec.record_fields import leaves

from hdl_testing import SMALL, payloads, receive, records_of, send, simulate


def test_power_table_reads_one_cycle_late_and_holds_without_enable():
    cfg = SMALL
    dut = PowerTable(cfg)
    rng = np.random.default_rng(5)
    table = rng.integers(0, 1 << cfg.power_data_bits, cfg.power_entries)
    reads = rng.integers(0, cfg.power_entries, 60)
    enables = rng.random(60) < 0.7

    async def bench(ctx):
        for addr, value in enumerate(table):
            ctx.set(dut.w_en, 1)
            ctx.set(dut.w_addr, addr)
            ctx.set(dut.w_data, int(value))
            await ctx.tick()
        ctx.set(dut.w_en, 0)
        expected = None
        for addr, en in zip(reads, enables):
            ctx.set(dut.r_addr, int(addr))
            ctx.set(dut.r_en, int(en))
            await ctx.tick()
            if en:
                expected = table[addr]
            if expected is not None:
                assert ctx.get(dut.r_data) == expected

    simulate(dut, bench)


def test_palette_stage_keeps_order_under_stalls():
    cfg = SMALL
    dut = BumpPalette(cfg)
    rng = np.random.default_rng(6)
    nb = cfg.normal_bits
    palette = rng.integers(-(1 << (nb - 1)), 1 << (nb - 1), (cfg.palette_entries, 3))
    count = 80
    cols = {"gouraud": rng.integers(0, 256, (count, 3)), "texel": rng.integers(0, 256, (count, 3)),
            "index": rng.integers(0, cfg.palette_entries, count), "end": rng.integers(0, 2, count)}
    frags = payloads("fragment", cfg, cols)
    out = {}

    async def producer(ctx):
        for addr, normal in enumerate(palette):
            ctx.set(dut.w_en, 1)
            ctx.set(dut.w_addr, addr)
            ctx.set(dut.w_data, [int(c) for c in normal])
            await ctx.tick()
        ctx.set(dut.w_en, 0)
        await send(ctx, dut.i, frags, rng, 0.3)

    async def consumer(ctx):
        out["got"] = await receive(ctx, dut.o, count, np.random.default_rng(7), 0.4)

    simulate(dut, producer, consumer)
    got = records_of("normal_fragment", cfg, out["got"])
    assert np.array_equal(got["normal"], palette[cols["index"]])
    for name in ("gouraud", "texel", "end"):
        assert np.array_equal(got[name], cols[name])


def test_skid_buffer_passes_everything_in_order_and_registers_ready():
    cfg = SMALL
    dut = SkidBuffer(color_layout(cfg))
    values = list(np.random.default_rng(8).integers(0, 1 << 24, 120))
    out = {}

    async def producer(ctx):
        await send(ctx, dut.i, values, np.random.default_rng(9), 0.3)

    async def consumer(ctx):
        out["got"] = await receive(ctx, dut.o, len(values), np.random.default_rng(10), 0.5)

    async def ready_is_a_register(ctx):
        # i.ready must not follow o.ready within a cycle.
        for _ in range(200):
            before = ctx.get(dut.i.ready)
            ctx.set(dut.o.ready, 1 - ctx.get(dut.o.ready))
            assert ctx.get(dut.i.ready) == before
            await ctx.tick()

    simulate(dut, producer, consumer)
    assert out["got"] == [int(v) for v in values]
    simulate(SkidBuffer(color_layout(cfg)), ready_is_a_register)


def _state_payloads(cfg, triangles):
    """Bump states whose slot i has light/half x = 100 + i and colours 10 i + (0..2, 5..7), to recognise the slot."""
    slot, c = np.arange(cfg.n_lights)[:, None], np.arange(3)
    light = np.where(c == 0, 100 + slot, c)
    cols = {"light": light, "half": -light, "diffuse_color": 10 * slot + c, "specular_color": 10 * slot + c + 5}
    count = len(triangles)
    cols = {name: np.broadcast_to(value, (count,) + value.shape) for name, value in cols.items()}
    return payloads("bump_state", cfg, cols, enable=np.asarray(triangles))


@pytest.mark.parametrize("skip, state_stall", [(False, 0.0), (True, 0.0), (False, 0.8)])
def test_light_loop_issues_each_enabled_light_once_in_order(skip, state_stall):
    cfg = EngineConfig(n_lights=4, normal_source="direct", skip_unperturbed=skip)
    dut = LightLoop(cfg)
    patterns = list(range(16))  # every enable pattern of four slots
    per_triangle = 3
    states = _state_payloads(cfg, patterns)
    rng = np.random.default_rng(11)
    count = len(patterns) * per_triangle
    normals = rng.integers(-300, 300, (count, 3))
    normals[::3] = (0, 0, cfg.normal_one - 1)  # the unperturbed code, first of every triangle
    cols = {"normal": normals, "gouraud": np.repeat(np.arange(count)[:, None] % 256, 3, axis=1),
            "texel": np.zeros((count, 3), np.int64),
            "end": (np.arange(count) % per_triangle == per_triangle - 1).astype(np.int64)}
    frags = payloads("normal_fragment", cfg, cols)
    enable = np.repeat(patterns, per_triangle)
    unperturbed = np.all(normals == (0, 0, cfg.normal_one - 1), axis=1)
    mask = np.where(unperturbed & skip, 0, enable)
    ops_per_frag = np.maximum(1, [bin(int(v)).count("1") for v in mask])
    total_ops = int(ops_per_frag.sum())
    out = {}

    async def states_in(ctx):
        # A late state record must hold its triangle's fragments back.
        await send(ctx, dut.state, states, np.random.default_rng(15), state_stall)

    async def frags_in(ctx):
        await send(ctx, dut.frag, frags)

    async def ops_out(ctx):
        out["cycles"] = []
        out["ops"] = await receive(ctx, dut.ops, total_ops, cycles=out["cycles"])

    simulate(dut, states_in, frags_in, ops_out)
    ops = records_of("light_op", cfg, out["ops"])
    if not state_stall:
        # No bubbles: one op per cycle from the first to the last.
        assert np.array_equal(np.diff(out["cycles"]), np.ones(total_ops - 1))
    starts = np.concatenate([[0], np.cumsum(ops_per_frag)[:-1]])
    assert np.array_equal(np.flatnonzero(ops["first"]), starts)
    assert np.array_equal(np.flatnonzero(ops["last"]), starts + ops_per_frag - 1)
    for frag, (start, length) in enumerate(zip(starts, ops_per_frag)):
        slots = [i for i in range(cfg.n_lights) if mask[frag] >> i & 1]
        if slots:
            assert list(ops["light"][start:start + length, 0]) == [100 + i for i in slots]
            assert list(ops["half"][start:start + length, 0]) == [-100 - i for i in slots]
            assert list(ops["diffuse_color"][start:start + length, 1]) == [10 * i + 1 for i in slots]
            assert list(ops["specular_color"][start:start + length, 2]) == [10 * i + 7 for i in slots]
        else:   # the one op of a fragment without a light: black colours zero its terms
            assert not ops["diffuse_color"][start].any() and not ops["specular_color"][start].any()
        assert all(ops["gouraud"][start:start + length, 0] == frag % 256)
        assert np.all(ops["normal"][start:start + length] == normals[frag])


def _blend_with_table(cfg):
    m = Module()
    m.submodules.blend = blend = BlendingUnit(cfg)
    table = None
    if cfg.specular_unit:
        m.submodules.table = table = PowerTable(cfg)
        m.d.comb += [table.r_en.eq(blend.power_en), table.r_addr.eq(blend.power_addr),
                     blend.power_data.eq(table.r_data)]
        if cfg.power_weight_frac:
            m.d.comb += blend.power_next.eq(table.r_next)
    return m, blend, table


def _expected_blend(cfg, ops, table):
    """Colours per fragment from the model's stage functions, op by op (vectorized over ops)."""
    normals = ops["normal"]
    ends = np.flatnonzero(ops["last"])
    starts = np.flatnonzero(ops["first"])
    acc_d = acc_s = np.zeros((len(ends), 3), dtype=np.int64)
    if cfg.diffuse_unit:
        fd = model.diffuse_intensity(cfg, model.raw_dot(normals, ops["light"]))
        colour = ops["diffuse_color"]
        acc_d = np.add.reduceat(fd[:, None] * colour, starts, axis=0)
    if cfg.specular_unit:
        addr = model.power_address(cfg, model.raw_dot(normals, ops["half"]))
        fs = model.specular_intensity(cfg, table[None, :], np.zeros(len(addr), np.intp), addr)
        colour = ops["specular_color"]
        acc_s = np.add.reduceat(fs[:, None] * colour, starts, axis=0)
    g, t = ops["gouraud"][ends], ops["texel"][ends]
    return model.combine_fixed(cfg, g, t, acc_d, acc_s)


@pytest.mark.parametrize("cfg", [
    SMALL,
    EngineConfig(n_lights=2, specular_unit=False, normal_source="direct", pipeline_order="texture-blend"),
    EngineConfig(n_lights=3, diffuse_unit=False, normal_source="direct", power_addr_bits=3),
], ids=["both", "diffuse-only", "specular-only"])
def test_blending_unit_against_the_model_stage_functions(cfg):
    rng = np.random.default_rng(12)
    lights = rng.integers(1, cfg.n_lights + 1, 40)
    count = int(lights.sum())
    first = np.zeros(count, np.int64)
    first[np.concatenate([[0], np.cumsum(lights)[:-1]])] = 1
    last = np.zeros(count, np.int64)
    last[np.cumsum(lights) - 1] = 1
    cols = {"first": first, "last": last}
    drawn = {}
    for leaf in leaves("light_op", cfg):
        if leaf.field in cols:
            continue
        per_fragment = leaf.field in ("normal", "gouraud", "texel")
        if leaf.signed:
            lo, hi = -(1 << (leaf.width - 1)), 1 << (leaf.width - 1)
        else:
            lo, hi = 0, 1 << leaf.width
        values = rng.integers(lo, hi, len(lights) if per_fragment else count)
        drawn.setdefault(leaf.field, []).append(np.repeat(values, lights) if per_fragment else values)
    cols.update({name: np.stack(columns, axis=1) for name, columns in drawn.items()})
    ops_in = payloads("light_op", cfg, cols)
    table = rng.integers(0, 1 << cfg.power_data_bits, cfg.power_entries)
    m, blend, power = _blend_with_table(cfg)
    out = {}

    async def producer(ctx):
        if power is not None:
            for addr, value in enumerate(table):
                ctx.set(power.w_en, 1)
                ctx.set(power.w_addr, addr)
                ctx.set(power.w_data, int(value))
                await ctx.tick()
            ctx.set(power.w_en, 0)
        await send(ctx, blend.ops, ops_in, np.random.default_rng(13), 0.2)

    async def consumer(ctx):
        out["colours"] = await receive(ctx, blend.color, len(lights), np.random.default_rng(14), 0.3)

    simulate(m, producer, consumer)
    got = records_of("color", cfg, out["colours"])
    colours = np.stack([got[name] for name in ("r", "g", "b")], axis=1)
    assert np.array_equal(colours, _expected_blend(cfg, records_of("light_op", cfg, ops_in), table))


def test_blending_unit_latency_and_one_op_per_cycle():
    cfg = EngineConfig(n_lights=2, normal_source="direct", specular_unit=False)
    m, blend, _ = _blend_with_table(cfg)
    count = 12
    cols = {leaf.field: np.zeros((count, 3), np.int64) for leaf in leaves("light_op", cfg)}
    cols.update(first=np.ones(count, np.int64), last=np.ones(count, np.int64))
    ops_in = payloads("light_op", cfg, cols)
    out = {"cycles": []}

    async def producer(ctx):
        await send(ctx, blend.ops, ops_in)

    async def consumer(ctx):
        await receive(ctx, blend.color, count, cycles=out["cycles"])

    simulate(m, producer, consumer)
    # The first op is offered in cycle 0 and transfers then; its colour is valid `latency` cycles later,
    # the count of the unit's own registers: four of them (the colour leaves from the last).
    assert blend.latency == 4
    assert out["cycles"] == list(range(blend.latency, blend.latency + count))
