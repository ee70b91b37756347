"""The pysim engine: the RTL fragment pipeline in Amaranth's own simulator.

``run(stream)`` drives :class:`gbump.hdl.top.FragmentPipeline` with a whole
fragment stream and returns the colours it computes, cycle counts and the
driver's counters as an :class:`~gbump.testbench.simulation.protocol.EngineResult`. The
per-cycle rules (table loads while ``idle``, the ``state`` record beside a
triangle's first fragment, seeded stalls on both sides) are those of
:mod:`gbump.testbench.simulation.protocol`, in the same order as the Verilator engine's
harness, so the two engines report the same cycle counts.

The simulator runs some thousand cycles a second: a few hundred fragments
per call, not frames. :class:`PysimDriver` exposes the per-cycle loop to
tests that drive the design themselves (a reset in the middle of a stream).
"""

from __future__ import annotations

import time

from amaranth.hdl import ClockDomain, Elaboratable, Module
from amaranth.sim import Simulator

from gbump.hdl.top import FragmentPipeline
from gbump.model.config import EngineConfig, require_config
from gbump.model.spec.records import FragmentStream

# _Payloads and prepare live with the packer (no Amaranth); imported here for the driver and its users.
from gbump.testbench.simulation.packing import PackedStream, _Payloads, prepare
from gbump.testbench.simulation.protocol import COUNTERS, WATCHDOG_CYCLES, DrivePlan, EngineError, EngineResult
from gbump.testbench.simulation.stalls import StallPattern

__all__ = ["PysimEngine", "PysimDriver", "Bench", "prepare", "run"]


class Bench(Elaboratable):
    """The pipeline under an explicit ``sync`` domain, so that a test can pulse its reset."""

    def __init__(self, dut: FragmentPipeline):
        self.dut = dut
        self.domain = ClockDomain("sync")

    def elaborate(self, platform):
        m = Module()
        m.domains.sync = self.domain
        m.submodules.dut = self.dut
        return m


class PysimDriver:
    """The protocol loop of :mod:`gbump.testbench.simulation.protocol` for one pipeline in a simulation."""

    def __init__(self, dut: FragmentPipeline):
        self.dut = dut
        self.cfg = dut.cfg

    def prepare(self, stream: FragmentStream):
        """The drive plan and packed payloads of ``stream`` (raises GbumpError on bad input)."""
        if stream.cfg != self.cfg:
            raise ValueError("the stream's configuration is not the pipeline's")
        return prepare(stream)

    async def drive(self, ctx, plan: DrivePlan, packed: PackedStream, stalls: StallPattern,
                    stop_after: int | None = None):
        """Run the stream from the current cycle; return (colour payload ints, counters).

        ``stop_after`` ends the run after that many cycles even if colours are
        missing (for tests that reset the design mid-stream).
        """
        dut, cfg = self.dut, self.cfg
        p = _Payloads(packed, plan)
        n_frags, n_states, n_loads = len(p.frag), len(p.state), len(p.load_at)
        count = dict.fromkeys(COUNTERS, 0)
        power_entries = cfg.power_entries if cfg.specular_unit else 0
        palette_entries = cfg.palette_entries if cfg.normal_source == "palette" else 0
        wires = _Wires(ctx, dut)
        colors: list[int] = []
        next_frag = next_state = next_load = firsts_offered = 0
        cycle = quiet = 0
        offering = False
        entry, load_length = -1, 0
        while len(colors) < n_frags and (stop_after is None or cycle < stop_after):
            progress = False
            wires.set("frag_valid", 0)
            wires.set("state_valid", 0)
            wires.set("power_we", 0)
            wires.set("palette_we", 0)
            sink_ready = not stalls.output_stalled(cycle)
            wires.set("color_ready", int(sink_ready))

            if (entry < 0 and not offering and next_frag < n_frags and next_load < n_loads
                    and p.load_at[next_load] == next_frag):
                # Rule 2: a load waits for idle, then starts in this cycle.
                if ctx.get(dut.idle):
                    entry = 0
                    power, palette = p.load_power[next_load] >= 0, p.load_palette[next_load] >= 0
                    load_length = max(power_entries if power else 0, palette_entries if palette else 0)
                    count["power_reloads"] += power
                    count["palette_reloads"] += palette
                else:
                    count["load_wait_cycles"] += 1
            elif entry < 0 and not offering and next_frag < n_frags:
                # Rule 3: offer the next fragment unless the input pattern withholds it.
                if stalls.input_stalled(cycle):
                    count["input_stall_cycles"] += 1
                else:
                    offering = True
                    firsts_offered += p.first[next_frag]
            if entry >= 0:
                # Rule 1: one entry of each table being loaded per cycle.
                count["load_cycles"] += 1
                table = p.load_power[next_load]
                if table >= 0 and entry < power_entries:
                    wires.set("power_we", 1)
                    wires.set("power_addr", entry)
                    wires.set("power_data", p.power[table][entry])
                palette = p.load_palette[next_load]
                if palette >= 0 and entry < palette_entries:
                    wires.set("palette_we", 1)
                    wires.set("palette_addr", entry)
                    wires.set("palette_data", p.palette[palette][entry])
            if offering:
                wires.set("frag_valid", 1)
                wires.set("frag_payload", p.frag[next_frag])
            # A triangle's state is offered from its first fragment's offer until taken.
            state_offered = next_state < firsts_offered
            if state_offered:
                if next_state >= n_states:
                    raise EngineError(f"pysim engine: more first fragments than bump states (cycle {cycle})")
                wires.set("state_valid", 1)
                wires.set("state_payload", p.state[next_state])

            _, _, frag_ready, state_ready, color_valid, color_payload = await ctx.tick().sample(
                dut.frag.ready, dut.state.ready, dut.color.valid, dut.color.payload.as_value())
            frag_moves = offering and frag_ready
            state_moves = state_offered and state_ready
            if offering and not frag_moves:
                count["input_wait_cycles"] += 1
            if color_valid and not sink_ready:
                count["output_stall_cycles"] += 1
            if color_valid and sink_ready:
                colors.append(color_payload)
                progress = True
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
                    entry = -1
                    next_load += 1
            quiet = 0 if progress else quiet + 1
            if quiet > WATCHDOG_CYCLES:
                raise EngineError(f"pysim engine: deadlock: no port moved for {WATCHDOG_CYCLES} cycles "
                                  f"(cycle {cycle})")
        count.update(cycles=cycle, fragments_in=next_frag, states_in=next_state, colors_out=len(colors))
        if stop_after is None:
            await self._check_drained(ctx, wires)
            if next_state != n_states:
                raise EngineError(f"pysim engine: the RTL took {next_state} bump states, not {n_states}")
        return colors, count

    async def _check_drained(self, ctx, wires):
        # The Verilator harness stops at the last colour; here the pipeline also has
        # to fall idle with no colour left over, or a fragment was duplicated.
        wires.set("frag_valid", 0)
        wires.set("state_valid", 0)
        wires.set("color_ready", 1)
        for _ in range(4):
            _, _, color_valid, idle = await ctx.tick().sample(self.dut.color.valid, self.dut.idle)
            if color_valid:
                raise EngineError("pysim engine: the RTL sent more colours than it was sent fragments")
        if not idle:
            raise EngineError("pysim engine: the RTL is not idle after its last colour")


class _Wires:
    """Input ports, written only when their value changes (each write re-runs the design)."""

    def __init__(self, ctx, dut):
        self._ctx = ctx
        self._ports = {
            "frag_valid": dut.frag.valid, "frag_payload": dut.frag.payload.as_value(),
            "state_valid": dut.state.valid, "state_payload": dut.state.payload.as_value(),
            "color_ready": dut.color.ready,
        }
        if hasattr(dut, "power_we"):
            self._ports.update(power_we=dut.power_we, power_addr=dut.power_addr, power_data=dut.power_data)
        if hasattr(dut, "palette_we"):
            self._ports.update(palette_we=dut.palette_we, palette_addr=dut.palette_addr,
                               palette_data=dut.palette_data.as_value())
        self._values = {}

    def set(self, name, value):
        port = self._ports.get(name)
        if port is not None and self._values.get(name) != value:
            self._ctx.set(port, value)
            self._values[name] = value


class PysimEngine:
    """Runs fragment streams on a fresh simulation of ``FragmentPipeline(cfg)`` each.

    Parameters
    ----------
    cfg : EngineConfig
    """

    name = "pysim"

    def __init__(self, cfg: EngineConfig):
        self.cfg = require_config(cfg, "PysimEngine")

    def run(self, stream: FragmentStream, stall_seed: int | None = None, stall_prob: float = 0.0,
            *, stalls: StallPattern | None = None) -> EngineResult:
        """The RTL's colours of every fragment of ``stream``, with cycles and counters.

        ``stall_prob`` withholds ``frag.valid`` and ``color.ready`` each with
        that probability per cycle, from the seeded pattern ``stall_seed``;
        ``stalls`` gives the two sides' patterns explicitly instead.
        """
        start = time.perf_counter()
        if stalls is None:
            stalls = StallPattern(stall_seed or 0, stall_prob, stall_prob)
        if stream.cfg != self.cfg:
            raise ValueError("the stream's configuration is not the engine's")
        plan, packed = prepare(stream)
        dut = FragmentPipeline(self.cfg)
        driver = PysimDriver(dut)
        outcome = {}

        async def bench(ctx):
            outcome["colors"], outcome["counters"] = await driver.drive(ctx, plan, packed, stalls)

        sim = Simulator(Bench(dut))
        sim.add_clock(1e-8)
        sim.add_testbench(bench)
        sim.run()
        counters = outcome["counters"]
        colors = packed.colors_from_ints(outcome["colors"])
        return EngineResult(colors, counters["cycles"], self.name, counters, time.perf_counter() - start)


def run(stream: FragmentStream, stall_seed: int | None = None, stall_prob: float = 0.0,
        *, stalls: StallPattern | None = None) -> EngineResult:
    """Run ``stream`` on the pysim engine of its configuration (see :meth:`PysimEngine.run`)."""
    return PysimEngine(stream.cfg).run(stream, stall_seed, stall_prob, stalls=stalls)
