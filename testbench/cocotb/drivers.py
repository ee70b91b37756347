"""cocotb drivers of the fragment pipeline's input ports: fragments, bump states, table loads, the colour sink.

Each driver owns its ports and follows the protocol of ``docs/rtl.md``. They
are clocked by :class:`gbump.testbench.cocotb.bench.PipelineBench`, which
calls, once per cycle while the clock is low, ``drive(cycle)`` on each in
the order of ``gbump.testbench.simulation.protocol`` (loads and fragments,
then states, with the sink first), samples the handshakes in the
``ReadOnly`` phase, and after the rising edge calls ``commit``. That order
is the project's engines' order, so a cocotb run reports their cycle count.
"""

from __future__ import annotations

from gbump.testbench.simulation.protocol import EngineError
from gbump.testbench.simulation.stalls import StallPattern

__all__ = ["Port", "FragmentDriver", "StateDriver", "TableLoader", "ColorSink"]


class Port:
    """One DUT input: writes only when the value changes (each write costs a simulator call)."""

    def __init__(self, handle, value: int = 0):
        self.handle = handle
        self.last = None
        self.set(value)

    def set(self, value: int) -> None:
        if value != self.last:
            self.handle.value = value
            self.last = value


class FragmentDriver:
    """Offers the fragments in order on ``frag``; withholds ``valid`` by the input stall pattern.

    Parameters
    ----------
    dut : the ``gbump_fragment_pipeline`` handle
    payloads : list of int
        Every fragment's ``frag__payload``, ``first`` bit included.
    first : list of bool
    stalls : StallPattern
    """

    def __init__(self, dut, payloads, first, stalls: StallPattern):
        self.payloads, self.first, self.stalls = payloads, first, stalls
        self.valid = Port(dut.frag__valid)
        self.payload = Port(dut.frag__payload)
        self.ready = dut.frag__ready
        self.next = 0
        self.offering = False
        self.firsts_offered = 0
        self.stall_cycles = self.wait_cycles = 0

    @property
    def done(self) -> bool:
        return self.next == len(self.payloads)

    def offer(self, cycle: int) -> None:
        """Rule 3: offer the next fragment unless the input pattern withholds it in ``cycle``."""
        if self.stalls.input_stalled(cycle):
            self.stall_cycles += 1
        else:
            self.offering = True
            self.firsts_offered += self.first[self.next]

    def drive(self) -> None:
        self.valid.set(int(self.offering))
        if self.offering:
            self.payload.set(self.payloads[self.next])

    def sample(self) -> bool:
        """Whether the fragment offered moves on this edge (read in the ReadOnly phase)."""
        moves = self.offering and bool(self.ready.value)
        if self.offering and not moves:
            self.wait_cycles += 1
        return moves

    def commit(self, moved: bool) -> None:
        if moved:
            self.next += 1
            self.offering = False


class StateDriver:
    """``state`` as a stream of its own: record j from the cycle its first fragment is offered until taken."""

    def __init__(self, dut, payloads):
        self.payloads = payloads
        self.valid = Port(dut.state__valid)
        self.payload = Port(dut.state__payload)
        self.ready = dut.state__ready
        self.next = 0
        self.offered = False

    def drive(self, firsts_offered: int) -> None:
        self.offered = self.next < firsts_offered
        if self.offered and self.next >= len(self.payloads):
            raise EngineError("cocotb bench: more first fragments than bump states")
        self.valid.set(int(self.offered))
        if self.offered:
            self.payload.set(self.payloads[self.next])

    def sample(self) -> bool:
        return self.offered and bool(self.ready.value)

    def commit(self, moved: bool) -> None:
        self.next += moved


class TableLoader:
    """Writes a power table and/or palette through the write ports, one entry of each per cycle.

    Parameters
    ----------
    dut : the DUT handle
    power, palette : list of list of int
        Each table's entries as port values (empty without the unit / in direct mode).
    """

    def __init__(self, dut, power, palette):
        self.tables = {"power": power, "palette": palette}
        self.ports = {name: tuple(Port(getattr(dut, f"{name}_{part}")) for part in ("we", "addr", "data"))
                      for name, tables in self.tables.items() if tables}
        self.entry = -1
        self.length = 0
        self.selection = (-1, -1)

    @property
    def busy(self) -> bool:
        return self.entry >= 0

    def start(self, power: int, palette: int) -> None:
        """Begin loading power table ``power`` and/or palette ``palette`` (-1: keep that one)."""
        self.selection = (power, palette)
        self.entry = 0
        self.length = max(len(self.tables["power"][power]) if power >= 0 else 0,
                          len(self.tables["palette"][palette]) if palette >= 0 else 0)

    def drive(self) -> None:
        for table, index in zip(("power", "palette"), self.selection):
            if table not in self.ports:
                continue
            we, addr, data = self.ports[table]
            entries = self.tables[table][index] if index >= 0 else ()
            if self.busy and self.entry < len(entries):
                we.set(1)
                addr.set(self.entry)
                data.set(entries[self.entry])
            else:
                we.set(0)

    def commit(self) -> bool:
        """After the edge: advance; True when the load has written its last entry."""
        if not self.busy:
            return False
        self.entry += 1
        if self.entry == self.length:
            self.entry = -1
            self.selection = (-1, -1)
            return True
        return False


class ColorSink:
    """Drives ``color__ready``: high unless the output stall pattern withholds it."""

    def __init__(self, dut, stalls: StallPattern):
        self.stalls = stalls
        self.ready = Port(dut.color__ready)
        self.is_ready = False

    def drive(self, cycle: int) -> None:
        self.is_ready = not self.stalls.output_stalled(cycle)
        self.ready.set(int(self.is_ready))
