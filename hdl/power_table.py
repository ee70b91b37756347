"""The specular power table: ``x**s`` samples, loaded at run time like a colour LUT."""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal, unsigned
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from gbump.model.config import require_config

__all__ = ["PowerTable"]


class PowerTable(wiring.Component):
    """``2**power_addr_bits`` entries of ``power_data_bits`` unsigned bits (U1.(d-1)).

    The table holds one shininess; the driver rewrites it between triangles
    (see ``docs/rtl.md``). Reset does not clear it, as it does not clear a
    colour LUT. With ``power_interp = "linear"`` the entries sit in two banks,
    even and odd addresses, so that one read gives entry j and entry j + 1
    (``r_next``) at the cost of one memory's bits: the interpolating read of
    one light per clock needs no second port.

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
    r_next : Out
        Interpolating tables only: entry ``r_addr + 1`` beside ``r_data``
        (for the last entry, entry 0: its interpolation weight is 0).
    memory : Memory, or banks : (Memory, Memory)
        The storage, reachable by tests: one memory, or the even and odd banks.
    """

    def __init__(self, cfg):
        cfg = require_config(cfg, "PowerTable")
        if not cfg.specular_unit:
            raise ValueError("PowerTable needs EngineConfig.specular_unit = True: the table belongs to that unit")
        self._cfg = cfg
        members = {
            "w_en": In(1),
            "w_addr": In(cfg.power_addr_bits),
            "w_data": In(cfg.power_data_bits),
            "r_en": In(1),
            "r_addr": In(cfg.power_addr_bits),
            "r_data": Out(cfg.power_data_bits),
        }
        shape = unsigned(cfg.power_data_bits)
        # Ports are made here, not in elaborate(), so that elaborating twice adds none.
        if cfg.power_weight_frac:
            self.banks = tuple(Memory(shape=shape, depth=cfg.power_entries // 2, init=[]) for _ in range(2))
            self._ports = [(bank.write_port(), bank.read_port()) for bank in self.banks]
            members["r_next"] = Out(cfg.power_data_bits)
        else:
            self.memory = Memory(shape=shape, depth=cfg.power_entries, init=[])
            self._ports = [(self.memory.write_port(), self.memory.read_port())]
        super().__init__(members)

    @property
    def cfg(self):
        return self._cfg

    def elaborate(self, platform):
        m = Module()
        if len(self._ports) == 1:
            m.submodules.memory = self.memory
            (write, read), = self._ports
            m.d.comb += [write.en.eq(self.w_en), write.addr.eq(self.w_addr), write.data.eq(self.w_data),
                         read.en.eq(self.r_en), read.addr.eq(self.r_addr), self.r_data.eq(read.data)]
            return m
        # Entry j is bank j % 2, row j // 2; entries j and j + 1 are rows (j + 1) // 2
        # of the even bank and j // 2 of the odd one, whichever j is.
        m.submodules.even, m.submodules.odd = self.banks
        (even_w, even_r), (odd_w, odd_r) = self._ports
        for bank, write in enumerate((even_w, odd_w)):
            m.d.comb += [write.en.eq(self.w_en & (self.w_addr[0] == bank)),
                         write.addr.eq(self.w_addr[1:]), write.data.eq(self.w_data)]
        odd_addr = Signal()  # r_addr's bank, as the data it read
        with m.If(self.r_en):
            m.d.sync += odd_addr.eq(self.r_addr[0])
        m.d.comb += [
            even_r.en.eq(self.r_en), even_r.addr.eq((self.r_addr + 1)[1:]),
            odd_r.en.eq(self.r_en), odd_r.addr.eq(self.r_addr[1:]),
            self.r_data.eq(Mux(odd_addr, odd_r.data, even_r.data)),
            self.r_next.eq(Mux(odd_addr, even_r.data, odd_r.data)),
        ]
        return m
