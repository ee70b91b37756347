"""The pysim engine's driver: the protocol rules of :mod:`gbump.testbench.protocol` as an
Amaranth async testbench.

This is the Python twin of ``testbench/verilator/harness.cpp``: the same
decisions in the same order each cycle, on the same packed payload words,
so both engines see the same stalls and report the same cycles and counters.
"""

from __future__ import annotations

import time

import numpy as np
from amaranth.sim import Simulator

from gbump.hdl.top import FragmentPipeline
from gbump.hdl.verilog import port_description
from gbump.model.records import FragmentStream

from .packing import pack_stream
from .ports import PortMap
from .protocol import COUNTERS, WATCHDOG_CYCLES, EngineError, EngineResult, plan_stream
from .stalls import StallPattern

__all__ = ["PysimEngine", "run"]


def _as_int(row) -> int:
    return int.from_bytes(np.ascontiguousarray(row, dtype="<u4").tobytes(), "little")


class PysimEngine:
    """Amaranth's simulator on :class:`~gbump.hdl.top.FragmentPipeline`; one fresh
    simulation per run, so every run starts from reset."""

    name = "pysim"

    def __init__(self, cfg):
        self.cfg = cfg

    def run(self, stream: FragmentStream, stalls: StallPattern | None = None) -> EngineResult:
        start = time.perf_counter()
        stalls = stalls or StallPattern()
        plan = plan_stream(stream)
        dut = FragmentPipeline(self.cfg)
        ports = PortMap.from_json(port_description(dut), self.cfg)
        packed = pack_stream(stream, plan, ports)
        colors = np.zeros((len(stream.fragments), ports.stream("color", "payload").words), dtype=np.uint32)
        counters = dict.fromkeys(COUNTERS, 0)
        failure = []

        async def bench(ctx):
            failure.extend(await _drive(ctx, dut, plan, packed, stalls, colors, counters))

        sim = Simulator(dut)
        sim.add_clock(1e-8)
        sim.add_testbench(bench)
        sim.run()
        if failure:
            raise EngineError(f"pysim engine: {failure[0]} (cycle {counters['cycles']})")
        return EngineResult(packed.colors_from(colors), counters["cycles"], self.name, counters,
                            time.perf_counter() - start)


async def _drive(ctx, dut, plan, packed, stalls, colors, count) -> list[str]:
    """Run the whole stream; fill ``colors`` and ``count``; return a failure message, if any."""
    n, n_loads = len(plan.first), len(plan.load_at)
    first = plan.first
    has_power, has_palette = hasattr(dut, "power_we"), hasattr(dut, "palette_we")
    power_entries = packed.power.shape[1] if has_power else 0
    palette_entries = packed.palette.shape[1] if has_palette else 0
    frag_payload, state_payload = dut.frag.payload.as_value(), dut.state.payload.as_value()
    color_payload = dut.color.payload.as_value()
    palette_data = dut.palette_data.as_value() if has_palette else None
    color_words = colors.shape[1]
    next_frag = next_state = next_load = done = firsts_offered = 0
    cycle = quiet = 0
    offering = False
    entry, load_length = -1, 0
    while done < n:
        progress = False
        ctx.set(dut.frag.valid, 0)
        ctx.set(dut.state.valid, 0)
        if has_power:
            ctx.set(dut.power_we, 0)
        if has_palette:
            ctx.set(dut.palette_we, 0)
        sink_ready = not stalls.output_stalled(cycle)
        ctx.set(dut.color.ready, sink_ready)

        if entry < 0 and not offering and next_frag < n and next_load < n_loads \
                and plan.load_at[next_load] == next_frag:
            if ctx.get(dut.idle):
                entry = 0
                p, q = plan.load_power[next_load] >= 0, plan.load_palette[next_load] >= 0
                load_length = max(power_entries if p else 0, palette_entries if q else 0)
                count["power_reloads"] += int(p)
                count["palette_reloads"] += int(q)
            else:
                count["load_wait_cycles"] += 1
        elif entry < 0 and not offering and next_frag < n:
            if stalls.input_stalled(cycle):
                count["input_stall_cycles"] += 1
            else:
                offering = True
                firsts_offered += int(first[next_frag])
        if entry >= 0:
            count["load_cycles"] += 1
            table = plan.load_power[next_load]
            if has_power and table >= 0 and entry < power_entries:
                ctx.set(dut.power_we, 1)
                ctx.set(dut.power_addr, entry)
                ctx.set(dut.power_data, _as_int(packed.power[table, entry]))
            palette = plan.load_palette[next_load]
            if has_palette and palette >= 0 and entry < palette_entries:
                ctx.set(dut.palette_we, 1)
                ctx.set(dut.palette_addr, entry)
                ctx.set(palette_data, _as_int(packed.palette[palette, entry]))
        if offering:
            ctx.set(dut.frag.valid, 1)
            ctx.set(frag_payload, _as_int(packed.frag[next_frag]))
        state_valid = next_state < firsts_offered
        if state_valid:
            if next_state >= len(packed.state):
                return ["the RTL did not take exactly one bump state per triangle"]
            ctx.set(dut.state.valid, 1)
            ctx.set(state_payload, _as_int(packed.state[next_state]))

        frag_moves = offering and ctx.get(dut.frag.ready)
        state_moves = state_valid and ctx.get(dut.state.ready)
        color_valid = ctx.get(dut.color.valid)
        if offering and not frag_moves:
            count["input_wait_cycles"] += 1
        if color_valid and not sink_ready:
            count["output_stall_cycles"] += 1
        if color_valid and sink_ready:
            if done >= n:
                return ["the RTL sent more colours than it was sent fragments"]
            value = ctx.get(color_payload)
            colors[done] = [(value >> (32 * w)) & 0xFFFF_FFFF for w in range(color_words)]
            done += 1
            progress = True
        await ctx.tick()
        cycle += 1

        if state_moves:
            next_state += 1
            progress = True
        if frag_moves:
            next_frag += 1
            offering = False
            progress = True
        if entry >= 0:
            progress = True
            entry += 1
            if entry == load_length:
                entry, next_load = -1, next_load + 1
        quiet = 0 if progress else quiet + 1
        if quiet > WATCHDOG_CYCLES:
            count["cycles"] = cycle
            return [f"deadlock: no port moved for {WATCHDOG_CYCLES} cycles"]
    count.update(cycles=cycle, fragments_in=next_frag, states_in=next_state, colors_out=done)
    if next_frag != n:
        return ["the RTL sent more colours than it was sent fragments"]
    if next_state != len(packed.state):
        return ["the RTL did not take exactly one bump state per triangle"]
    return []


_ENGINES: dict = {}


def run(stream: FragmentStream, stalls: StallPattern | None = None) -> EngineResult:
    """Run ``stream`` on a pysim engine of its configuration."""
    engine = _ENGINES.get(stream.cfg)
    if engine is None:
        engine = _ENGINES[stream.cfg] = PysimEngine(stream.cfg)
    return engine.run(stream, stalls)
