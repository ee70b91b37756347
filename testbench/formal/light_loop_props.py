"""Formal harness of :class:`gbump.hdl.light_loop.LightLoop`.

Free inputs: the ``state`` and ``frag`` streams (any payloads) and
``ops.ready``. Assumed: both input streams keep the stream rules. The
harness keeps its own record of the bump state and of the fragment it
expects in the loop (the sequencing rule of ``docs/rtl.md``: one op per
enabled slot, lowest first; one op with k = 0 when none is enabled or the
fragment is skipped) and asserts:

- the op stream keeps the stream rules;
- a first fragment is taken together with exactly one bump state, any other
  fragment without one;
- one op sequence per fragment, in order: a fragment is taken only when the
  previous one's last op leaves, ops are offered exactly while a fragment is
  held, ``first``/``last`` bracket each sequence;
- each op carries its fragment's normal, Gouraud colour and texel, and the
  slot's vectors (or vertex vectors), colours and k (k = 0 for the lone op of a
  fragment without a light), so no light is skipped, repeated or reordered.
"""

from __future__ import annotations

from amaranth.hdl import Assert, Assume, Cat, Module, Mux, ResetSignal, Signal
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In

from gbump.hdl.layouts import normal_fragment_layout, state_layout
from gbump.hdl.light_loop import LightLoop

from gbump.testbench.formal.stream_rules import stream_rule

__all__ = ["LightLoopProperties"]


class LightLoopProperties(wiring.Component):
    """The light loop of ``cfg`` between free inputs and the assertions above.

    ``unit`` replaces the unit under proof (tests pass a faulty one to see a proof fail).
    """

    def __init__(self, cfg, unit=None):
        self._cfg = cfg
        self.unit = unit if unit is not None else LightLoop(cfg)
        super().__init__({
            "state": In(stream.Signature(state_layout(cfg))),
            "frag": In(stream.Signature(normal_fragment_layout(cfg))),
            "ops_ready": In(1),
        })

    def elaborate(self, platform):
        m = Module()
        cfg, unit = self._cfg, self.unit
        n = cfg.n_lights
        m.submodules.unit = unit
        wiring.connect(m, wiring.flipped(self.state), unit.state)
        wiring.connect(m, wiring.flipped(self.frag), unit.frag)
        m.d.comb += [unit.ops.ready.eq(self.ops_ready), Assume(~ResetSignal())]

        state_in = stream_rule(m, unit.state, Assume, "state")
        frag_in = stream_rule(m, unit.frag, Assume, "frag")
        op_out = stream_rule(m, unit.ops, Assert, "ops")

        # The harness's own record: the bump state, the held fragment, the slots to go.
        bump = Signal(state_layout(cfg))
        held = Signal(normal_fragment_layout(cfg))
        holding = Signal()
        remaining = Signal(n)
        first_op = Signal()
        frag = unit.frag.p
        m.d.comb += Assert(state_in == (frag_in & frag.first), "a bump state not taken with a first fragment")
        enable = Mux(frag.first, unit.state.p.enable, bump.enable)
        if cfg.skip_unperturbed:
            normal = frag.normal
            flat = (normal[0] == 0) & (normal[1] == 0) & (normal[2] == cfg.normal_one - 1)
            enable = Mux(flat, 0, enable)
        if cfg.unit_switch:
            enable = Mux(Cat(*(frag[f"{unit}_off"] for unit in cfg.units)).all(), 0, enable)
        with m.If(state_in):
            m.d.sync += bump.eq(unit.state.p)

        later = remaining & (remaining - 1)
        op = unit.ops.p
        m.d.comb += [
            Assert(unit.ops.valid == holding, "ops offered while no fragment is held, or none while one is"),
            Assert(~frag_in | ~holding | (op_out & (later == 0)), "a fragment taken before the previous one's last op"),
        ]
        with m.If(unit.ops.valid):
            m.d.comb += [
                Assert(op.first == first_op, "first does not mark a fragment's first op"),
                Assert(op.last == (later == 0), "last does not mark a fragment's last op"),
                Assert(op.normal.as_value() == held.normal.as_value(), "an op with another fragment's normal"),
                Assert(op.gouraud.as_value() == held.gouraud.as_value(), "an op with another fragment's colour"),
                Assert(op.texel.as_value() == held.texel.as_value(), "an op with another fragment's texel"),
                Assert(op.k == _lowest(remaining, [bump.lights[i].k for i in range(n)], 0), "an op with the wrong k"),
            ]
            for name, _ in bump.lights.shape().elem_shape:
                if name != "k":
                    values = [bump.lights[i][name].as_value() for i in range(n)]
                    with m.If(remaining != 0):
                        m.d.comb += Assert(op[name].as_value() == _lowest(remaining, values, values[0]),
                                           f"an op with the wrong slot's {name}")

        with m.If(frag_in):
            m.d.sync += [held.eq(frag), remaining.eq(enable), first_op.eq(1), holding.eq(1)]
        with m.Elif(op_out):
            m.d.sync += [remaining.eq(later), first_op.eq(0)]
            with m.If(later == 0):
                m.d.sync += holding.eq(0)
        return m


def _lowest(mask, values, default):
    """``values[i]`` of the lowest set bit i of ``mask``, ``default`` when none is set."""
    result = default
    for i in reversed(range(len(values))):
        result = Mux(mask[i], values[i], result)
    return result
