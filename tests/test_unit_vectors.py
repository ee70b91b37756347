"""The per-unit vectors of ``gbump vectors`` (``units/``) replayed on the units alone in Amaranth's simulator.

The light loop, fed ``frag.hex`` and ``state.hex`` (each stream on its own,
with stalls), must issue exactly ``ops.hex``; the blending unit with a power
table, fed ``ops.hex`` with the tables of ``loads.hex`` written while it is
idle, must give exactly ``expected.hex``.
"""

import numpy as np
import pytest
from amaranth.hdl import Elaboratable, Module

from gbump.hdl.blend import BlendingUnit
from gbump.hdl.light_loop import LightLoop
from gbump.hdl.power_table import PowerTable
from gbump.testbench.export.vectors import export_vectors
from gbump.testbench.simulation.stalls import StallPattern

from hdl_testing import SMALL, code_stream, receive, send, simulate

# Palette lookup, vertex vectors with weights and the unperturbed skip in one configuration.
CFG = SMALL.replace(half_vector="interpolated", light_vector="interpolated", skip_unperturbed=True)


def _hex(path):
    return [int(line, 16) for line in path.read_text().split()]


@pytest.fixture(scope="module")
def units(tmp_path_factory):
    cfg = CFG
    stream = code_stream(cfg, seed=61, triangles=6, per_triangle=[3, 1, 5, 2, 4, 3], tables=3, palettes=2)
    folder = tmp_path_factory.mktemp("vectors")
    export_vectors(stream, folder, StallPattern(), "unit vectors")
    return cfg, folder / "units"


def test_the_light_loop_issues_the_exported_ops(units):
    cfg, folder = units
    frags, states, ops = (_hex(folder / "light_loop" / name) for name in ("frag.hex", "state.hex", "ops.hex"))
    dut = LightLoop(cfg)
    rng = np.random.default_rng(1)
    got = {}

    async def frag_in(ctx):
        await send(ctx, dut.frag, frags, rng, 0.3)

    async def state_in(ctx):
        await send(ctx, dut.state, states, rng, 0.3)

    async def ops_out(ctx):
        got["ops"] = await receive(ctx, dut.ops, len(ops), rng, 0.3)

    simulate(dut, frag_in, state_in, ops_out)
    assert got["ops"] == ops


class _BlendWithTable(Elaboratable):
    def __init__(self, cfg):
        self.blend, self.table = BlendingUnit(cfg), PowerTable(cfg)

    def elaborate(self, platform):
        m = Module()
        m.submodules.blend, m.submodules.table = self.blend, self.table
        m.d.comb += [self.table.r_en.eq(self.blend.power_en), self.table.r_addr.eq(self.blend.power_addr),
                     self.blend.power_data.eq(self.table.r_data)]
        if self.table.cfg.power_weight_frac:
            m.d.comb += self.blend.power_next.eq(self.table.r_next)
        return m


def test_the_blending_unit_gives_the_exported_colours(units):
    cfg, folder = units
    ops, expected = _hex(folder / "blend" / "ops.hex"), _hex(folder / "blend" / "expected.hex")
    loads = {v & 0xFFFF_FFFF: v >> 32 for v in _hex(folder / "blend" / "loads.hex")}
    power = np.array(_hex(folder / "blend" / "power.hex")).reshape(-1, cfg.power_entries)
    bench = _BlendWithTable(cfg)
    blend, table = bench.blend, bench.table
    rng = np.random.default_rng(2)
    got = {}

    async def ops_in(ctx):
        for i, op in enumerate(ops):
            if i in loads:
                while ctx.get(blend.busy):
                    await ctx.tick()
                for e, entry in enumerate(power[loads[i]]):
                    ctx.set(table.w_en, 1)
                    ctx.set(table.w_addr, e)
                    ctx.set(table.w_data, int(entry))
                    await ctx.tick()
                ctx.set(table.w_en, 0)
            await send(ctx, blend.ops, [op], rng, 0.2)

    async def colours_out(ctx):
        got["colours"] = await receive(ctx, blend.color, len(expected), rng, 0.2)

    simulate(bench, ops_in, colours_out)
    assert got["colours"] == expected
