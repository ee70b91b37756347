"""The ``color`` monitor and the scoreboard: every colour against the golden model's, and coverage.

:class:`ColorMonitor` sees each transfer on ``color`` (``valid && ready`` in
a cycle) and hands the payload to :class:`Scoreboard`, which holds the
model's colours (``fragment_stage_fixed`` of the same stream), compares in
stream order and keeps every mismatch. Coverage is the project's bins
(:mod:`gbump.testbench.simulation.coverage`): the model's arithmetic events
on the stream plus the run's protocol counters.
"""

from __future__ import annotations

import numpy as np

from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.packing import from_ints, unpack
from gbump.model.spec.record_fields import record_width
from gbump.model.spec.records import FragmentStream

from gbump.testbench.simulation.coverage import measure_coverage
from gbump.testbench.simulation.protocol import EngineError, EngineResult

__all__ = ["ColorMonitor", "Scoreboard"]


class ColorMonitor:
    """Samples ``color__valid`` and ``color__payload`` in the ReadOnly phase; reports each transfer."""

    def __init__(self, dut, sink, scoreboard: "Scoreboard"):
        self.valid, self.payload = dut.color__valid, dut.color__payload
        self.sink, self.scoreboard = sink, scoreboard
        self.stall_cycles = 0

    def sample(self) -> bool:
        """Whether a colour moved on this edge (and was handed to the scoreboard)."""
        if not self.valid.value:
            return False
        if not self.sink.is_ready:
            self.stall_cycles += 1
            return False
        self.scoreboard.receive(self.payload.value.to_unsigned())
        return True


class Scoreboard:
    """The model's colours of ``stream``; :meth:`receive` takes the RTL's in order.

    Attributes
    ----------
    expected : uint16 ndarray (N, 3)
    received : list of int
        Colour payloads in arrival order.
    stats : dict
        The model's stage statistics of the stream (for coverage).
    """

    def __init__(self, stream: FragmentStream):
        self.stream = stream
        self.stats: dict = {}
        self.expected = fragment_stage_fixed(stream, self.stats)
        self.received: list[int] = []

    def receive(self, payload: int) -> None:
        if len(self.received) >= len(self.expected):
            raise EngineError("cocotb bench: the RTL sent more colours than it was sent fragments")
        self.received.append(payload)

    @property
    def complete(self) -> bool:
        return len(self.received) == len(self.expected)

    def colors(self) -> np.ndarray:
        """(received, 3) uint16 colours of the payloads received so far."""
        cfg = self.stream.cfg
        columns = unpack("color", cfg, from_ints(self.received, record_width("color", cfg)))
        return np.stack([columns[c] for c in ("r", "g", "b")], axis=1).astype(np.uint16)

    def mismatches(self) -> np.ndarray:
        """Indices of the fragments whose colour differs from the model's."""
        got = self.colors()
        return np.flatnonzero(np.any(got != self.expected[:len(got)], axis=1))

    def coverage(self, result: EngineResult) -> dict:
        """The coverage bins of the run (model events and the run's counters)."""
        return measure_coverage(self.stream, self.stats, result)
