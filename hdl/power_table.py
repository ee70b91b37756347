"""The specular power table: ``x**s`` samples, loaded at run time like a colour LUT."""

from __future__ import annotations

from amaranth.hdl import Module, unsigned
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from gbump.model.config import require_config

__all__ = ["PowerTable"]


class PowerTable(wiring.Component):
    """``2**power_addr_bits`` entries of ``power_data_bits`` unsigned bits (U1.(d-1)).

    The table holds one shininess; the driver rewrites it between triangles
    (see ``docs/rtl.md``). Reset does not clear it, as it does not clear a
    colour LUT.

    Parameters
    ----------
    cfg : EngineConfig
        Must have the specular unit (the table is part of it).

    Attributes
    ----------
    w_en, w_addr, w_data : In
        Write port: ``w_data`` is stored at ``w_addr`` on a clock edge with ``w_en`` high.
    r_en, r_addr : In
        Read port, synchronous: ``r_data`` shows entry ``r_addr`` one cycle
        after an edge with ``r_en`` high, and holds while ``r_en`` is low.
    r_data : Out
    memory : Memory
        The storage, reachable by tests.
    """

    def __init__(self, cfg):
        cfg = require_config(cfg, "PowerTable")
        if not cfg.specular_unit:
            raise ValueError("PowerTable needs EngineConfig.specular_unit = True: the table belongs to that unit")
        self._cfg = cfg
        self.memory = Memory(shape=unsigned(cfg.power_data_bits), depth=cfg.power_entries, init=[])
        # Ports are made here, not in elaborate(), so that elaborating twice adds none.
        self._write = self.memory.write_port()
        self._read = self.memory.read_port()
        super().__init__({
            "w_en": In(1),
            "w_addr": In(cfg.power_addr_bits),
            "w_data": In(cfg.power_data_bits),
            "r_en": In(1),
            "r_addr": In(cfg.power_addr_bits),
            "r_data": Out(cfg.power_data_bits),
        })

    @property
    def cfg(self):
        return self._cfg

    def elaborate(self, platform):
        m = Module()
        m.submodules.memory = self.memory
        m.d.comb += [
            self._write.en.eq(self.w_en),
            self._write.addr.eq(self.w_addr),
            self._write.data.eq(self.w_data),
            self._read.en.eq(self.r_en),
            self._read.addr.eq(self.r_addr),
            self.r_data.eq(self._read.data),
        ]
        return m
