"""Formal harness of :class:`gbump.hdl.blend.BlendingUnit`.

Free inputs: the op stream (valid, payload: any normal, vectors, colours
and k), the power-table data and ``color.ready``. Assumed: the op stream
keeps the stream rules and brackets each fragment's ops with ``first`` …
``last``, as the light loop does. Asserted:

- the colour stream keeps the stream rules;
- one colour per fragment: colours never outnumber fragments, at most the
  pipeline's depth (``blend_latency(cfg)``, counted from the registers the
  unit builds) are in flight, none when the unit is not busy;
- saturation, not wrapping: adding light never darkens, so each colour is at
  least its own fragment's Gouraud colour (a wrapped sum would fall below),
  and a fragment at full Gouraud colour comes out at full colour. Colours
  are paired with their fragments through an in-order queue.

The texel is assumed white (``color_max``), where texture modulation is the
identity: the floor is then the Gouraud colour itself, and the proof needs
no multiplier of its own beside the unit's (with one, z3 takes minutes).
"""

from __future__ import annotations

from amaranth.hdl import Array, Assert, Assume, Module, ResetSignal, Signal
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In
from amaranth.utils import ceil_log2

from gbump.hdl.blend import BlendingUnit, blend_latency
from gbump.hdl.layouts import op_layout

from gbump.testbench.formal.stream_rules import stream_rule

__all__ = ["BlendProperties"]

class BlendProperties(wiring.Component):
    """The blending unit of ``cfg`` between free inputs and the assertions above.

    ``unit`` replaces the unit under proof (tests pass a faulty one to see a proof fail).
    """

    def __init__(self, cfg, unit=None):
        self._cfg = cfg
        self.unit = unit if unit is not None else BlendingUnit(cfg)
        members = {"ops": In(stream.Signature(op_layout(cfg))), "color_ready": In(1)}
        if cfg.specular_unit:
            members["power_data"] = In(cfg.power_data_bits)
            if cfg.power_weight_frac:
                members["power_next"] = In(cfg.power_data_bits)
        super().__init__(members)

    def elaborate(self, platform):
        m = Module()
        cfg, unit = self._cfg, self.unit
        m.submodules.unit = unit
        wiring.connect(m, wiring.flipped(self.ops), unit.ops)
        m.d.comb += unit.color.ready.eq(self.color_ready)
        if cfg.specular_unit:
            m.d.comb += unit.power_data.eq(self.power_data)
            if cfg.power_weight_frac:
                m.d.comb += unit.power_next.eq(self.power_next)
        m.d.comb += Assume(~ResetSignal())

        op_in = stream_rule(m, unit.ops, Assume, "ops")
        color_out = stream_rule(m, unit.color, Assert, "color")

        # The ops of one fragment: `first` exactly after a `last` (and at the start).
        expect_first = Signal(init=1)
        with m.If(unit.ops.valid):
            m.d.comb += Assume(unit.ops.p.first == expect_first)
        with m.If(op_in):
            m.d.sync += expect_first.eq(unit.ops.p.last)

        # Each fragment's floor colour and full-scale flag, queued in order.
        op = unit.ops.p
        with m.If(unit.ops.valid):
            m.d.comb += Assume(all_max(cfg, op.texel))
        # A queue longer than the pipeline is deep, so that a surplus fragment is caught, not
        # overwritten; a power of two, so that its indices wrap by themselves.
        latency = blend_latency(cfg)
        slots = 1 << ceil_log2(latency + 1)
        floors = Array(Signal(3 * cfg.color_bits, name=f"floor_{i}") for i in range(slots))
        full = Array(Signal(name=f"full_{i}") for i in range(slots))
        head = Signal(range(slots))
        tail = Signal(range(slots))
        in_flight = Signal(range(slots + 1))
        fragment_in = op_in & op.last
        with m.If(fragment_in):
            m.d.sync += [
                floors[tail].eq(op.gouraud.as_value()),
                full[tail].eq(all_max(cfg, op.gouraud)),
                tail.eq(tail + 1),
            ]
        with m.If(color_out):
            m.d.sync += head.eq(head + 1)
        m.d.sync += in_flight.eq(in_flight + fragment_in - color_out)

        m.d.comb += [
            Assert(in_flight <= latency, "more fragments in flight than pipeline stages"),
            Assert(~unit.color.valid | (in_flight > 0), "a colour without a fragment"),
            Assert(unit.busy | (in_flight == 0), "a fragment lost: the unit is idle with a colour owed"),
        ]
        out = unit.color.p
        with m.If(unit.color.valid):
            floor = floors[head]
            for c, name in enumerate(("r", "g", "b")):
                lo = floor[c * cfg.color_bits:(c + 1) * cfg.color_bits]
                m.d.comb += Assert(out[name] >= lo, f"{name} below the unlit colour: a sum wrapped")
                m.d.comb += Assert(~full[head] | (out[name] == cfg.color_max),
                                   f"{name} not saturated at full Gouraud colour")
        return m


def all_max(cfg, rgb):
    return (rgb[0] == cfg.color_max) & (rgb[1] == cfg.color_max) & (rgb[2] == cfg.color_max)
