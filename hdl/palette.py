"""The bump palette: up to 256 surface orientations addressed by the fragment's index."""

from __future__ import annotations

from amaranth.hdl import Module, Signal
from amaranth.lib import stream, wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from gbump.hdl.layouts import fragment_layout, normal_fragment_layout, vector_layout
from gbump.model.config import require_config

__all__ = ["BumpPalette"]


class BumpPalette(wiring.Component):
    """A pipeline stage that replaces each fragment's palette index by its normal.

    ``2**palette_index_bits`` entries of three signed ``normal_bits`` codes,
    written at run time. The read is synchronous, so the stage holds one
    fragment; a stalled stage keeps the read port disabled, which keeps the
    normal in the port's output register.

    Parameters
    ----------
    cfg : EngineConfig
        Must have ``normal_source = "palette"``.

    Attributes
    ----------
    w_en, w_addr, w_data : In
        Write port (``w_data`` is a :func:`vector_layout` of ``normal_bits``).
    i : In(stream.Signature(fragment_layout(cfg)))
        Fragments with a palette index.
    o : Out(stream.Signature(normal_fragment_layout(cfg)))
        The same fragments with their normal, in order.
    busy : Out(1)
        A fragment is held in the stage.
    memory : Memory
    """

    def __init__(self, cfg):
        cfg = require_config(cfg, "BumpPalette")
        if cfg.normal_source != "palette":
            raise ValueError(
                f"BumpPalette needs EngineConfig.normal_source = 'palette', not {cfg.normal_source!r}")
        self._cfg = cfg
        normal = vector_layout(cfg.normal_bits)
        self.memory = Memory(shape=normal, depth=cfg.palette_entries, init=[])
        self._write = self.memory.write_port()
        self._read = self.memory.read_port()
        super().__init__({
            "w_en": In(1),
            "w_addr": In(cfg.palette_index_bits),
            "w_data": In(normal),
            "i": In(stream.Signature(fragment_layout(cfg))),
            "o": Out(stream.Signature(normal_fragment_layout(cfg))),
            "busy": Out(1),
        })

    @property
    def cfg(self):
        return self._cfg

    def elaborate(self, platform):
        m = Module()
        m.submodules.memory = self.memory
        cfg = self._cfg
        m.d.comb += [
            self._write.en.eq(self.w_en),
            self._write.addr.eq(self.w_addr),
            self._write.data.eq(self.w_data),
        ]

        # The stage's normal is the read port's own register; the rest is held beside it.
        kept = {name: Signal(field.shape, name=name) for name, field in fragment_layout(cfg) if name != "index"}
        take = self.i.valid & self.i.ready
        m.d.comb += [
            self.i.ready.eq(~self.o.valid | self.o.ready),
            self._read.addr.eq(self.i.p.index),
            self._read.en.eq(take),
            self.o.p.normal.eq(self._read.data),
            *(self.o.p[name].eq(value) for name, value in kept.items()),
            self.busy.eq(self.o.valid),
        ]
        with m.If(take):
            m.d.sync += [*(value.eq(self.i.p[name]) for name, value in kept.items()), self.o.valid.eq(1)]
        with m.Elif(self.o.ready):
            m.d.sync += self.o.valid.eq(0)
        return m
