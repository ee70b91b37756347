"""The whole cocotb testbench of the fragment pipeline: drivers, monitor and scoreboard for one stream.

:class:`PipelineBench` takes a ``FragmentStream``, packs it with the project's
one packer, and runs it through a DUT that is the generated
``gbump_fragment_pipeline``, by the per-cycle rules of
``gbump.testbench.simulation.protocol`` (the same cycle count and counters
as the pysim and Verilator engines). Drop it into any cocotb test::

    bench = PipelineBench(dut, stream, StallPattern(seed=1, input_probability=0.1, output_probability=0.1))
    result = await bench.run()          # EngineResult: colours, cycles, counters
    assert len(bench.scoreboard.mismatches()) == 0
"""

from __future__ import annotations

import time

from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, ReadOnly, RisingEdge

from gbump.model.spec.records import FragmentStream

from gbump.testbench.cocotb.drivers import ColorSink, FragmentDriver, Port, StateDriver, TableLoader
from gbump.testbench.cocotb.scoreboard import ColorMonitor, Scoreboard
from gbump.testbench.simulation.protocol import COUNTERS, WATCHDOG_CYCLES, EngineError, EngineResult
from gbump.testbench.simulation.packing import _Payloads, prepare
from gbump.testbench.simulation.stalls import StallPattern

__all__ = ["PipelineBench", "CLOCK_NS"]

CLOCK_NS = 10


class PipelineBench:
    """Drivers, colour monitor and scoreboard of one stream on one DUT.

    Parameters
    ----------
    dut : cocotb handle of ``gbump_fragment_pipeline``
    stream : FragmentStream
    stalls : StallPattern, optional
        ``frag.valid`` and ``color.ready`` stalls (default none).
    start_clock : bool
        Drive ``clk`` with a 10 ns clock (False when the testbench has its own).

    Attributes
    ----------
    frags, states, loader, sink : the drivers
    monitor : ColorMonitor
    scoreboard : Scoreboard
    """

    def __init__(self, dut, stream: FragmentStream, stalls: StallPattern | None = None, start_clock: bool = True,
                 watchdog: int = WATCHDOG_CYCLES):
        self.dut = dut
        self.stalls = stalls or StallPattern()
        self.watchdog = watchdog
        self.start_clock = start_clock
        cfg = stream.cfg
        self.plan, packed = prepare(stream)
        payloads = _Payloads(packed, self.plan)
        self.frags = FragmentDriver(dut, payloads.frag, payloads.first, self.stalls)
        self.states = StateDriver(dut, payloads.state)
        self.loader = TableLoader(dut, payloads.power if cfg.specular_unit else [],
                                  payloads.palette if cfg.normal_source == "palette" else [])
        self.sink = ColorSink(dut, self.stalls)
        self.scoreboard = Scoreboard(stream)
        self.monitor = ColorMonitor(dut, self.sink, self.scoreboard)
        self.counters = dict.fromkeys(COUNTERS, 0)

    async def reset(self) -> None:
        """Two cycles with ``rst`` high; ends with the clock low and ``rst`` low."""
        rst = Port(self.dut.rst, 1)
        for _ in range(2):
            await RisingEdge(self.dut.clk)
        await FallingEdge(self.dut.clk)
        rst.set(0)

    async def run(self) -> EngineResult:
        """Reset, run the whole stream, check the pipeline drains; the colours, cycles and counters."""
        start = time.perf_counter()
        clk = self.dut.clk
        if self.start_clock:
            Clock(clk, CLOCK_NS, unit="ns").start(start_high=False)
        await self.reset()
        count, plan = self.counters, self.plan
        loads = list(zip(plan.load_at.tolist(), plan.load_power.tolist(), plan.load_palette.tolist()))
        f, loader = self.frags, self.loader
        cycle = quiet = next_load = 0
        while not self.scoreboard.complete:
            self.sink.drive(cycle)
            idle_to_offer = not loader.busy and not f.offering and not f.done
            if idle_to_offer and next_load < len(loads) and loads[next_load][0] == f.next:
                # Rule 2: a load waits for idle, then starts in this cycle.
                if self.dut.idle.value:
                    _, power, palette = loads[next_load]
                    loader.start(power, palette)
                    count["power_reloads"] += power >= 0
                    count["palette_reloads"] += palette >= 0
                else:
                    count["load_wait_cycles"] += 1
            elif idle_to_offer:
                f.offer(cycle)
            count["load_cycles"] += loader.busy
            loader.drive()
            f.drive()
            self.states.drive(f.firsts_offered)
            await ReadOnly()
            frag_moves, state_moves, color_moves = f.sample(), self.states.sample(), self.monitor.sample()
            await RisingEdge(clk)
            await FallingEdge(clk)
            cycle += 1
            progress = frag_moves or state_moves or color_moves or loader.busy
            self.states.commit(state_moves)
            f.commit(frag_moves)
            next_load += loader.commit()
            quiet = 0 if progress else quiet + 1
            if quiet > self.watchdog:
                raise EngineError(f"cocotb bench: deadlock: no port moved for {self.watchdog} cycles (cycle {cycle})")
        count.update(cycles=cycle, fragments_in=f.next, states_in=self.states.next,
                     colors_out=len(self.scoreboard.received), input_stall_cycles=f.stall_cycles,
                     input_wait_cycles=f.wait_cycles, output_stall_cycles=self.monitor.stall_cycles)
        await self._check_drained()
        if self.states.next != len(self.states.payloads):
            raise EngineError(f"cocotb bench: the RTL took {self.states.next} bump states, "
                              f"not {len(self.states.payloads)}")
        return EngineResult(self.scoreboard.colors(), cycle, "cocotb", dict(count), time.perf_counter() - start)

    async def _check_drained(self) -> None:
        self.frags.valid.set(0)
        self.states.valid.set(0)
        self.sink.ready.set(1)
        for _ in range(4):
            await ReadOnly()
            if self.dut.color__valid.value:
                raise EngineError("cocotb bench: the RTL sent more colours than it was sent fragments")
            await RisingEdge(self.dut.clk)
            await FallingEdge(self.dut.clk)
        if not self.dut.idle.value:
            raise EngineError("cocotb bench: the RTL is not idle after its last colour")
