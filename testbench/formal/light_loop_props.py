"""Formal harness of :class:`gbump.hdl.light_loop.LightLoop`.

Free inputs: the ``state`` and ``frag`` streams (any payloads) and
``ops.ready``. Assumed: both input streams keep the stream rules (a payload
stays on its port until its transfer). The harness keeps its own count of
the slots the head fragment still has to issue (the sequencing rule of
``docs/rtl.md``: one op per enabled slot, lowest first; one op with black
colours when none is enabled or the fragment is skipped) and asserts:

- the op stream keeps the stream rules;
- ops are offered exactly while a fragment and a bump state are offered;
- a fragment is taken exactly with its last op, and the bump state exactly
  with the last op of a fragment that ends its triangle;
- ``first``/``last`` bracket each fragment's op sequence;
- each op carries the fragment's normal, Gouraud colour and texel, and the
  slot's vectors (or vertex vectors) and colours (black for the lone op of a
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

        # The harness's own record of the head fragment: its first op left, the slots to go.
        started = Signal()
        remaining = Signal(n)
        frag, bump = unit.frag.p, unit.state.p
        enable = bump.enable
        if cfg.skip_unperturbed:
            normal = frag.normal
            flat = (normal[0] == 0) & (normal[1] == 0) & (normal[2] == cfg.normal_one - 1)
            enable = Mux(flat, 0, enable)
        if cfg.unit_switch:
            enable = Mux(Cat(*(frag[f"{unit}_off"] for unit in cfg.units)).all(), 0, enable)
        mask = Mux(started, remaining, enable)
        later = mask & (mask - 1)
        op = unit.ops.p
        m.d.comb += [
            Assert(unit.ops.valid == (unit.frag.valid & unit.state.valid),
                   "ops offered without a fragment and a bump state, or none with both"),
            Assert(frag_in == (op_out & (later == 0)), "a fragment not taken exactly with its last op"),
            Assert(state_in == (frag_in & frag.end), "a bump state not taken exactly with its triangle's last op"),
        ]
        with m.If(unit.ops.valid):
            m.d.comb += [
                Assert(op.first == ~started, "first does not mark a fragment's first op"),
                Assert(op.last == (later == 0), "last does not mark a fragment's last op"),
                Assert(op.normal.as_value() == frag.normal.as_value(), "an op with another fragment's normal"),
                Assert(op.gouraud.as_value() == frag.gouraud.as_value(), "an op with another fragment's colour"),
                Assert(op.texel.as_value() == frag.texel.as_value(), "an op with another fragment's texel"),
            ]
            for name, _ in bump.lights.shape().elem_shape:
                values = [bump.lights[i][name].as_value() for i in range(n)]
                with m.If(mask != 0):
                    m.d.comb += Assert(op[name].as_value() == _lowest(mask, values, values[0]),
                                       f"an op with the wrong slot's {name}")
                if name.endswith("_color"):
                    with m.If(mask == 0):
                        m.d.comb += Assert(op[name].as_value() == 0, f"a fragment without a light with a {name}")

        with m.If(op_out):
            m.d.sync += [remaining.eq(later), started.eq(later != 0)]
        return m


def _lowest(mask, values, default):
    """``values[i]`` of the lowest set bit i of ``mask``, ``default`` when none is set."""
    result = default
    for i in reversed(range(len(values))):
        result = Mux(mask[i], values[i], result)
    return result
