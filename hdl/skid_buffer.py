"""A two-entry stream buffer whose ``i.ready`` is a register."""

from __future__ import annotations

from amaranth.hdl import Module, Signal
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In, Out

__all__ = ["SkidBuffer"]


class SkidBuffer(wiring.Component):
    """Passes a stream through at full rate and cuts the combinational ready path.

    ``i.ready`` is high while the spare entry is empty, so the producer never
    sees the consumer's ``o.ready`` combinationally: the whole fragment
    pipeline behind this buffer stalls on a register, not on a port.

    Parameters
    ----------
    layout : ShapeLike
        Payload shape.

    Attributes
    ----------
    i : In(stream.Signature(layout))
    o : Out(stream.Signature(layout))
    busy : Out(1)
        An entry is held.
    """

    def __init__(self, layout):
        self._layout = layout
        super().__init__({
            "i": In(stream.Signature(layout)),
            "o": Out(stream.Signature(layout)),
            "busy": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        head = Signal(self._layout)
        spare = Signal(self._layout)
        spare_valid = Signal()
        m.d.comb += [
            self.o.p.eq(head),
            self.i.ready.eq(~spare_valid),
            self.busy.eq(self.o.valid),
        ]
        push = self.i.valid & self.i.ready
        pop = self.o.valid & self.o.ready
        with m.If(pop):
            with m.If(spare_valid):
                m.d.sync += [head.eq(spare), spare_valid.eq(0)]
            with m.Elif(push):
                m.d.sync += head.eq(self.i.p)
            with m.Else():
                m.d.sync += self.o.valid.eq(0)
        with m.Elif(push):
            with m.If(self.o.valid):
                m.d.sync += [spare.eq(self.i.p), spare_valid.eq(1)]
            with m.Else():
                m.d.sync += [head.eq(self.i.p), self.o.valid.eq(1)]
        return m
