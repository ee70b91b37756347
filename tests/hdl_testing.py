"""Shared pieces of the RTL tests: batched combinational evaluation and code-level streams."""

from __future__ import annotations

import numpy as np
from amaranth.hdl import Cat, Module, Shape, Signal, Value
from amaranth.sim import Simulator

from gbump.model.config import EngineConfig
from gbump.model.spec.packing import as_ints, from_ints, pack, unpack
from gbump.model.spec.record_fields import record_width
from gbump.model.spec.records import FragmentStream, fill, fragment_dtype, triangle_dtype

__all__ = ["comb_eval", "code_stream", "simulate", "send", "receive", "payloads", "records_of", "SMALL"]

# A configuration small enough for quick simulation that still exercises every unit:
# 16-entry power table and palette (cheap reloads), 4 light slots.
SMALL = EngineConfig(power_addr_bits=4, palette_index_bits=4)


def simulate(module, *testbenches, deadline: int = 20_000):
    """Run async testbenches on ``module`` with a clock on the sync domain.

    A design that deadlocks fails the test after ``deadline`` cycles instead of hanging it.
    """
    sim = Simulator(module)
    sim.add_clock(1e-8)
    done = []

    def finishing(tb):
        async def wrapped(ctx):
            await tb(ctx)
            done.append(tb)
        return wrapped

    for tb in testbenches:
        sim.add_testbench(finishing(tb))
    sim.run_until(deadline * 1e-8)
    unfinished = [tb.__name__ for tb in testbenches if tb not in done]
    assert not unfinished, f"testbenches {unfinished} still waiting after {deadline} cycles"


def comb_eval(build, inputs: dict, vectors: dict, lanes: int = 32) -> dict:
    """Evaluate a combinational circuit on many input vectors at once.

    ``build(values)`` gets one Value per input name (of the shapes in
    ``inputs``) and returns a dict of output Values; it is instantiated
    ``lanes`` times so that one simulator step evaluates ``lanes`` vectors.
    Returns int64 arrays per output name.
    """
    names = list(inputs)
    shapes = {name: Shape.cast(inputs[name]) for name in names}
    in_width = sum(s.width for s in shapes.values())
    m = Module()
    bus_in = Signal(in_width * lanes)
    out_parts, out_shapes = [], None
    for lane in range(lanes):
        offset = lane * in_width
        values = {}
        for name in names:
            sig = Signal(shapes[name], name=f"{name}_{lane}")
            m.d.comb += sig.eq(bus_in[offset:offset + shapes[name].width])
            offset += shapes[name].width
            values[name] = sig
        outputs = build(values)
        if out_shapes is None:
            out_shapes = {k: Value.cast(v).shape() for k, v in outputs.items()}
        for k, v in outputs.items():
            sig = Signal(out_shapes[k], name=f"out_{k}_{lane}")
            m.d.comb += sig.eq(v)
            out_parts.append(sig)
    bus_out = Signal(sum(len(p) for p in out_parts))
    m.d.comb += bus_out.eq(Cat(*out_parts))

    count = len(next(iter(vectors.values())))
    columns = {name: np.asarray(vectors[name], dtype=np.int64).reshape(count) for name in names}
    results = {k: np.zeros(count, dtype=np.int64) for k in out_shapes}
    out_width = sum(s.width for s in out_shapes.values())

    async def bench(ctx):
        for start in range(0, count, lanes):
            packed = 0
            shift = 0
            stop = min(start + lanes, count)
            for i in range(start, start + lanes):
                for name in names:
                    w = shapes[name].width
                    value = int(columns[name][i]) if i < stop else 0
                    packed |= (value & ((1 << w) - 1)) << shift
                    shift += w
            ctx.set(bus_in, packed)
            word = ctx.get(bus_out)
            for lane, i in enumerate(range(start, stop)):
                shift = lane * out_width
                for k, s in out_shapes.items():
                    v = (word >> shift) & ((1 << s.width) - 1)
                    if s.signed and v >> (s.width - 1):
                        v -= 1 << s.width
                    results[k][i] = v
                    shift += s.width

    sim = Simulator(m)
    sim.add_testbench(bench)
    sim.run()
    return results


def code_stream(cfg: EngineConfig, seed: int, triangles: int, per_triangle, *, extreme: bool = False,
                enables=None, tables: int = 2, palettes: int = 1) -> FragmentStream:
    """A stream of raw codes over each field's whole range (what the RTL's ports can carry).

    ``extreme`` draws every value from its range's corners: normals and vectors
    at -2**(bits-1), 0 and the top code, colours 0 or full, k codes above 1.0,
    barycentric weights at a vertex, an edge's midpoint or (1/2, 1/4, 1/4),
    where the interpolation's rounding ties. ``enables`` (one per triangle)
    fixes the enable patterns; ``per_triangle`` is an int or one count per triangle.
    """
    rng = np.random.default_rng(seed)
    n = cfg.n_lights
    counts = np.broadcast_to(np.asarray(per_triangle), (triangles,)).astype(np.int64)

    def signed(bits, shape):
        lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
        if extreme:
            return rng.choice([lo, lo + 1, -1, 0, 1, hi - 1, hi], size=shape)
        return rng.integers(lo, hi + 1, size=shape)

    def unsigned(top, shape):
        if extreme:
            return rng.choice([0, 1, top - 1, top], size=shape)
        return rng.integers(0, top + 1, size=shape)

    tri = fill("bump_state", np.zeros(triangles, dtype=triangle_dtype(cfg)),
               light=signed(cfg.light_bits, (triangles, n, 3)),
               half=signed(cfg.vector_bits, (triangles, n, 3)),
               diffuse_color=unsigned(cfg.color_max, (triangles, n, 3)),
               specular_color=unsigned(cfg.color_max, (triangles, n, 3)),
               enable=rng.integers(0, 1 << n, triangles) if enables is None else enables,
               power_table=rng.integers(0, tables, triangles),
               palette=rng.integers(0, palettes, triangles))
    total = int(counts.sum())
    frag = fill("fragment", np.zeros(total, dtype=fragment_dtype(cfg)),
                triangle=np.repeat(np.arange(triangles), counts),
                gouraud=unsigned(cfg.color_max, (total, 3)),
                texel=unsigned(cfg.color_max, (total, 3)))
    normals = signed(cfg.normal_bits, (total, 3))
    for name in ("light_vertex", "half_vertex"):
        if name in tri.dtype.names:
            tri[name] = signed(cfg.vector_bits_of(name.removesuffix("_vertex")), (triangles, n, 3, 3))
    if "bary" in frag.dtype.names:
        frag["bary"] = _weights(rng, cfg.interp_frac_bits, total, extreme)
    normals[rng.random(total) < 0.2] = (0, 0, cfg.normal_one - 1)
    fill("fragment", frag, normal=normals, index=rng.integers(0, cfg.palette_entries, total))
    power = rng.integers(0, 1 << cfg.power_data_bits, (tables, cfg.power_entries))
    palette = signed(cfg.normal_bits, (palettes, cfg.palette_entries, 3))
    palette[:, 0] = (0, 0, cfg.normal_one - 1)
    for name in ("diffuse_off", "specular_off"):
        if name in frag.dtype.names:   # drawn last: the other fields stay as without the switch
            frag[name] = rng.random(total) < 0.3
    return FragmentStream(cfg, tri, frag, power, palette if palettes > 1 else palette[0])


def _weights(rng, frac_bits, count, extreme):
    """(count, 3) weights summing to exactly 2**frac_bits, in a random vertex order."""
    one = 1 << frac_bits
    if extreme:
        corners = np.array([[one, 0, 0], [one // 2, one // 2, 0], [one // 2, one // 4, one // 4]])
        weights = corners[rng.integers(0, len(corners), count)]
    else:
        cuts = np.sort(rng.integers(0, one + 1, (count, 2)), axis=1)
        weights = np.stack([cuts[:, 0], cuts[:, 1] - cuts[:, 0], one - cuts[:, 1]], axis=1)
    return rng.permuted(weights, axis=1)


async def send(ctx, port, payloads, rng=None, stall=0.0):
    """Offer each payload on stream ``port`` in turn, withholding ``valid`` at random."""
    for value in payloads:
        while rng is not None and rng.random() < stall:
            await ctx.tick()
        ctx.set(port.payload.as_value(), int(value))
        ctx.set(port.valid, 1)
        await ctx.tick().until(port.ready)
        ctx.set(port.valid, 0)


async def receive(ctx, port, count, rng=None, stall=0.0, cycles=None):
    """Take ``count`` payloads from stream ``port``, withholding ``ready`` at random.

    ``cycles``, if a list, receives the cycle number of each transfer.
    """
    got = []
    cycle = 0
    while len(got) < count:
        ready = not (rng is not None and rng.random() < stall)
        ctx.set(port.ready, int(ready))
        _, _, valid, payload = await ctx.tick().sample(port.valid, port.payload.as_value())
        if valid and ready:
            got.append(payload)
            if cycles is not None:
                cycles.append(cycle)
        cycle += 1
    ctx.set(port.ready, 0)
    return got


def payloads(kind: str, cfg: EngineConfig, records, **columns) -> list[int]:
    """The payload integers of records ``kind`` (the packer's words, as a simulator port takes them)."""
    return as_ints(pack(kind, cfg, records, **columns))


def records_of(kind: str, cfg: EngineConfig, values) -> dict:
    """The fields of payload integers of record ``kind`` (the unpacker's columns)."""
    return unpack(kind, cfg, from_ints(values, record_width(kind, cfg)))
