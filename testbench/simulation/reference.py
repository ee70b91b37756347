"""A driver written from the protocol of ``docs/rtl.md`` alone, so that the doc and the RTL cannot drift apart.

The engines' driver (:mod:`.pysim`, the Verilator harness, ``tb.v``) makes
its decisions in one fixed order, so that every engine reports the same
cycle count. This one follows only the doc's rules, as a user's testbench
would, with one independent process per port:

- the **fragment** process offers the fragments in order, withholding
  ``valid`` at random, and before a triangle whose power table or palette
  differs from the loaded one holds its first fragment back, waits for
  ``idle`` and writes the new entries, one per cycle ("Reloading the tables");
- the **state** process offers the bump-state records in triangle order as a
  stream of its own, each at a random moment after the previous record's
  transfer — early (before its first fragment is offered), with it, or
  late — and holds it until ``valid && ready``, which comes with the last
  light cycle of the triangle's last fragment ("One state per triangle");
- the **colour** process takes one colour per fragment, withholding
  ``ready`` at random, and checks that none follows the last.

:func:`reference_run` records the cycle of every transfer, so that a test can
check the doc's timing claims too: in direct mode a state record transfers in
the cycle of its triangle's last fragment, in palette mode at least one cycle later.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from amaranth.sim import Simulator

from gbump.hdl.top import FragmentPipeline
from gbump.model.errors import GbumpError
from gbump.model.spec.records import FragmentStream

from gbump.testbench.simulation.protocol import EngineError
from gbump.testbench.simulation.pysim import Bench, _Payloads, prepare

__all__ = ["ReferenceRun", "reference_run"]

# A record's moment relative to its first fragment's offer.
EARLY, WITH, LATE = range(3)


@dataclass
class ReferenceRun:
    """What the reference driver saw.

    Attributes
    ----------
    colors : uint16 ndarray (N, 3)
        The colour of every fragment, in stream order.
    frag_cycles, state_cycles, color_cycles : int ndarray
        The cycle of each transfer on ``frag``, ``state`` and ``color``.
    first, end : bool ndarray (N,)
        The fragment is its triangle's first, its last.
    cycles : int
        The cycle of the last colour, plus one.
    """

    colors: np.ndarray
    frag_cycles: np.ndarray
    state_cycles: np.ndarray
    color_cycles: np.ndarray
    first: np.ndarray
    end: np.ndarray
    cycles: int


def reference_run(stream: FragmentStream, seed: int = 0, stall: float = 0.3,
                  deadline: int = 200_000) -> ReferenceRun:
    """Run ``stream`` on ``FragmentPipeline(stream.cfg)`` in Amaranth's simulator with the reference driver.

    ``stall`` is the probability per cycle that the fragment process withholds
    ``valid`` and that the colour process withholds ``ready``; the state
    process draws its records' moments from the same seeded generator.
    A run that is not done after ``deadline`` cycles raises :class:`EngineError`.
    """
    if not 0.0 <= stall < 1.0:
        raise GbumpError(f"reference driver: stall probability must be in [0, 1), not {stall}")
    cfg = stream.cfg
    plan, packed = prepare(stream)
    payloads = _Payloads(packed, plan)
    frags, states, power, palette = payloads.frag, payloads.state, payloads.power, payloads.palette
    loads = {int(at): (int(p), int(q)) for at, p, q in zip(plan.load_at, plan.load_power, plan.load_palette)}
    first = plan.first.astype(bool)
    rng = np.random.default_rng(seed)
    dut = FragmentPipeline(cfg)
    seen = {"frag": [], "state": [], "color": [], "colors": []}
    firsts_offered = [0]  # first fragments offered so far, for the state process's "late" records

    def ticks(counter):
        async def tick(ctx, *signals):
            sampled = await ctx.tick().sample(*signals)
            counter[0] += 1
            return sampled[2:]
        return tick

    async def fragments(ctx):
        cycle = [0]
        tick = ticks(cycle)
        for i, payload in enumerate(frags):
            if i in loads:
                while not ctx.get(dut.idle):
                    await tick(ctx)
                await _write_tables(ctx, dut, cfg, loads[i], power, palette, tick)
            while rng.random() < stall:
                await tick(ctx)
            firsts_offered[0] += first[i]
            seen["frag"].append(await _offer(ctx, dut.frag, payload, tick, cycle))

    async def state_records(ctx):
        cycle = [0]
        tick = ticks(cycle)
        for j, payload in enumerate(states):
            moment = rng.integers(0, 3)
            if moment != EARLY:
                while firsts_offered[0] <= j:
                    await tick(ctx)
            if moment == LATE:
                for _ in range(rng.integers(1, 6)):
                    await tick(ctx)
            seen["state"].append(await _offer(ctx, dut.state, payload, tick, cycle))

    async def colours(ctx):
        cycle = [0]
        tick = ticks(cycle)
        while len(seen["colors"]) < len(frags):
            if cycle[0] > deadline:
                raise EngineError(f"reference driver: after {deadline} cycles {len(seen['frag'])} fragments, "
                                  f"{len(seen['state'])} states and {len(seen['colors'])} colours of "
                                  f"{len(frags)}, {len(states)}, {len(frags)} had moved")
            ready = rng.random() >= stall
            ctx.set(dut.color.ready, int(ready))
            valid, payload = await tick(ctx, dut.color.valid, dut.color.payload.as_value())
            if valid and ready:
                seen["colors"].append(payload)
                seen["color"].append(cycle[0] - 1)
        ctx.set(dut.color.ready, 1)
        for _ in range(4):
            valid, = await tick(ctx, dut.color.valid)
            if valid:
                raise EngineError("reference driver: the RTL sent more colours than it was sent fragments")
        if not ctx.get(dut.idle):
            raise EngineError("reference driver: the RTL is not idle after its last colour")

    sim = Simulator(Bench(dut))
    sim.add_clock(1e-8)
    for process in (fragments, state_records, colours):
        sim.add_testbench(process)
    sim.run()
    if len(seen["state"]) != len(states):
        raise EngineError(f"reference driver: the RTL took {len(seen['state'])} bump states, not {len(states)}")
    return ReferenceRun(packed.colors_from_ints(seen["colors"]), np.array(seen["frag"]), np.array(seen["state"]),
                        np.array(seen["color"]), first, plan.end.astype(bool), seen["color"][-1] + 1 if seen["color"] else 0)


async def _offer(ctx, port, payload, tick, cycle):
    """Offer ``payload`` on stream ``port`` and hold it until the transfer; return the transfer's cycle."""
    ctx.set(port.payload.as_value(), payload)
    ctx.set(port.valid, 1)
    while True:
        ready, = await tick(ctx, port.ready)
        if ready:
            break
    ctx.set(port.valid, 0)
    return cycle[0] - 1


async def _write_tables(ctx, dut, cfg, load, power, palette, tick):
    """Write the load's power table and/or palette, one entry of each per cycle (both ports at once)."""
    table, pal = load
    entries = max(cfg.power_entries if table >= 0 else 0, cfg.palette_entries if pal >= 0 else 0)
    for e in range(entries):
        if table >= 0 and e < cfg.power_entries:
            ctx.set(dut.power_we, 1)
            ctx.set(dut.power_addr, e)
            ctx.set(dut.power_data, power[table][e])
        else:
            _set_if(ctx, dut, "power_we", 0)
        if pal >= 0 and e < cfg.palette_entries:
            ctx.set(dut.palette_we, 1)
            ctx.set(dut.palette_addr, e)
            ctx.set(dut.palette_data.as_value(), palette[pal][e])
        else:
            _set_if(ctx, dut, "palette_we", 0)
        await tick(ctx)
    _set_if(ctx, dut, "power_we", 0)
    _set_if(ctx, dut, "palette_we", 0)


def _set_if(ctx, dut, name, value):
    if hasattr(dut, name):
        ctx.set(getattr(dut, name), value)
