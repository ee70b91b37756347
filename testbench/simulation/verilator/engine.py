"""The Verilator engine: one ctypes call runs a whole fragment stream.

Python packs every record into uint32 payload words (NumPy, whole columns),
hands the arrays to ``gbump_run`` in the compiled harness, and unpacks the
colours. The protocol loop, table loads, stalls and counters all run in C++.
The call runs on a thread of its own (ctypes releases the GIL) as soon as the
first fragments are packed: Python packs the rest while the RTL runs, and the
harness waits for a fragment not packed yet, in wall time, never in cycles.
"""

from __future__ import annotations

import ctypes
import threading
import time

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.spec.records import FragmentStream

from gbump.testbench.simulation.packing import pack_fragments, pack_stream
from gbump.testbench.simulation.protocol import COUNTERS, WATCHDOG_CYCLES, EngineError, EngineResult, plan_stream
from gbump.testbench.simulation.stalls import INPUT_LANE, OUTPUT_LANE, StallPattern
from gbump.testbench.simulation.verilator import harness_run, head_start
from gbump.testbench.simulation.verilator.build import Build, build

__all__ = ["VerilatorEngine", "run"]

_MASK = (1 << 64) - 1

_STATUS = {
    1: "deadlock: no port moved for {watchdog} cycles",
    2: "the RTL sent more colours than it was sent fragments",
    3: "the RTL did not take exactly one bump state per triangle",
}
# Fragments packed before the run starts, then in pieces of twice as many up to the largest:
# the RTL starts after a millisecond of packing, and the packer stays ahead of it.
_FIRST_PIECE, _LARGEST_PIECE = 4096, 65536


def _pointer(array, kind):
    return array.ctypes.data_as(kind)


class VerilatorEngine:
    """The compiled engine of one configuration; build once, run many streams.

    Parameters
    ----------
    cfg : EngineConfig
    compiled : Build, optional
        An existing build (default: :func:`build` of ``cfg``, from the cache if there).
    """

    name = "verilator"

    def __init__(self, cfg: EngineConfig, compiled: Build | None = None):
        self.cfg = cfg
        self.build = compiled or build(cfg)
        self.ports = self.build.ports
        self._lib = harness_run.load_library(self.build.library)
        self.layout = harness_run.layout(self._lib)
        self._check_layout()
        # Whether the harness found Verilator's scheduler entry points (harness.cpp, evaluate()).
        self.direct_schedule = bool(self._lib.gbump_direct_schedule())

    def _check_layout(self):
        layout = self.layout
        p = self.ports
        expected = [p.stream("state", "payload").words, p.stream("frag", "payload").words,
                    p.stream("color", "payload").words]
        if list(layout[:3]) != expected or layout[7] != len(COUNTERS):
            raise EngineError(f"{self.build.library}: built for word counts {list(layout[:3])}, "
                              f"the port map needs {expected}")

    def stall_decisions(self, stalls: StallPattern, cycles: int) -> tuple[np.ndarray, np.ndarray]:
        """The harness's own input and output stall decisions for cycles 0..cycles-1."""
        out = []
        for lane, threshold in ((INPUT_LANE, stalls.input_threshold), (OUTPUT_LANE, stalls.output_threshold)):
            decisions = np.zeros(cycles, dtype=np.uint8)
            self._lib.gbump_stalls(ctypes.c_uint64(stalls.seed & _MASK), ctypes.c_uint64(lane),
                                   ctypes.c_uint64(threshold), ctypes.c_uint64(cycles),
                                   _pointer(decisions, harness_run.U8))
            out.append(decisions.astype(bool))
        return out[0], out[1]

    def run(self, stream: FragmentStream, stall_seed: int | None = None, stall_prob: float = 0.0,
            *, stalls: StallPattern | None = None) -> EngineResult:
        """The RTL's colours of every fragment of ``stream``, with the cycles and counters.

        The stall arguments are those of :meth:`gbump.testbench.simulation.pysim.PysimEngine.run`:
        ``stall_prob`` on both sides from seed ``stall_seed``, or ``stalls`` explicitly.
        """
        if stalls is None:
            stalls = StallPattern(stall_seed or 0, stall_prob, stall_prob)
        return self.begin(stream, stalls=stalls).result()

    def begin(self, stream: FragmentStream, *, stalls: StallPattern) -> _Running:
        """:meth:`run` under way: returns once the RTL runs; its ``result()`` is run's."""
        if stream.cfg != self.cfg:
            raise ValueError("the stream's configuration is not the engine's")
        return _Running(self, stream, stalls)


class _Running:
    """One stream in the harness, started with its first fragments packed. A thread of its
    own packs the rest ahead of the run and unpacks the colours behind it.

    A run the command's head start began on the same words (``head_start.py``) is taken
    over instead, once every word but the fragments' is found equal; the packer compares
    the fragments' piece by piece, and at the first difference stops that run and starts
    this one's own.
    """

    def __init__(self, engine: VerilatorEngine, stream: FragmentStream, stalls: StallPattern):
        start = time.perf_counter()
        self.engine, self.lib, self.stream = engine, engine._lib, stream
        self.plan = plan = plan_stream(stream)
        self.packed = packed = pack_stream(stream, plan, fragments=False)
        n, ports = len(stream.fragments), engine.ports
        self.frag = np.empty((n, ports.stream("frag", "payload").words), dtype=np.uint32)
        # Contiguous copies that stay referenced until the run returns, by their names in the record.
        self.arrays = {
            "frag_words": self.frag,
            **{name: np.ascontiguousarray(a, dtype=np.uint32) for name, a in
               (("state_words", packed.state), ("power_words", packed.power), ("palette_words", packed.palette))},
            "first": np.ascontiguousarray(packed.first, dtype=np.uint8),
            **{name: np.ascontiguousarray(a, dtype=np.int64) for name, a in
               (("load_at", plan.load_at), ("load_power", plan.load_power), ("load_palette", plan.load_palette))},
        }
        self.scalars = {"n_frags": n, "n_states": len(self.arrays["state_words"]), "n_loads": len(plan.load_at),
                        "stall_seed": stalls.seed & _MASK, "input_threshold": stalls.input_threshold,
                        "output_threshold": stalls.output_threshold, "watchdog": WATCHDOG_CYCLES}
        self.pieces = _pieces(n)
        self.run = None
        self.head, self.head_start = head_start.claim(engine.build.library, self.scalars,
                                                      {k: v for k, v in self.arrays.items() if k != "frag_words"})
        if self.head is not None:
            self.run = self.head.run
            color_words = engine.layout[2]
            self.words = np.frombuffer(self.head.colors, dtype=np.uint32, count=n * color_words).reshape(n, color_words)
            self.cached_frag = np.frombuffer(self.head.bytes_of("frag_words"), dtype=np.uint32).reshape(self.frag.shape)
        else:
            first_piece = next(self.pieces, None)
            if first_piece is not None:
                self._pack(first_piece)   # an error here: nothing runs yet
            self.run = self._own_run(0 if first_piece is None else first_piece.stop)
        self.value = self.error = None
        self.packer = threading.Thread(target=self._follow, args=(start,), name="gbump-packer", daemon=True)
        self.packer.start()

    def _own_run(self, ready: int) -> harness_run.HarnessRun:
        """This run's record on the harness, started with fragments 0..ready-1 packed."""
        a = self.arrays
        self.words = np.zeros((len(self.frag), self.engine.ports.stream("color", "payload").words), dtype=np.uint32)
        record = harness_run.run_type(self.engine.layout[7])(
            **self.scalars, **{name: _pointer(a[name], kind) for name, (kind, _) in harness_run.ARRAYS.items()},
            color_words=_pointer(self.words, harness_run.U32), frags_ready=ready)
        return harness_run.HarnessRun(self.lib, record, keep=(a, self.words)).start()

    def result(self) -> EngineResult:
        """The run's result once it has ended, or its error."""
        self.packer.join()
        if self.error is not None:
            raise self.error
        return self.value

    def _follow(self, start: float) -> None:
        """The packer's thread: the rest of the fragments, then the colours, then the result."""
        try:
            status, colors = self._pack_and_unpack()
            self.value = self._result(status, colors, self.run.started if self.head else start)
            if status == 0 and self.head is None:
                head_start.remember(self.engine.build.library, self.engine.layout, self.scalars, self.arrays)
        except BaseException as e:   # result() raises it in the caller's thread
            self.error = e

    def _pack_and_unpack(self) -> tuple[int, np.ndarray]:
        """``gbump_run``'s status and the (N, 3) colours."""
        colors = np.zeros((len(self.frag), 3), dtype=np.uint16)
        try:
            for rows in self.pieces:
                self._pack(rows)
                if self.head is not None and not np.array_equal(self.frag[rows], self.cached_frag[rows]):
                    self.head_start = head_start.refuse(self.head, "other fragment words")
                    self.head = self.run = None
            if self.run is None:
                self.run = self._own_run(len(self.frag))   # in place of the refused one, every fragment packed
            for rows in _pieces(len(self.frag)):
                if self.run.wait_colors(rows.stop) < rows.stop:
                    break   # the run stopped short: its status says why
                colors[rows] = self.packed.colors_from(self.words[rows])
        finally:
            if self.run is not None and not self.run.record.finished:
                self.run.stop()   # a run waiting for a fragment returns
        return self.run.join(), colors

    def _result(self, status: int, colors: np.ndarray, start: float) -> EngineResult:
        record, engine = self.run.record, self.engine
        if status:
            message = _STATUS.get(status, f"harness status {status}").format(watchdog=WATCHDOG_CYCLES)
            raise EngineError(f"verilator engine: {message} (cycle {record.counters[0]})")
        counters = dict(zip(COUNTERS, (int(v) for v in record.counters)))
        return EngineResult(colors, counters["cycles"], engine.name, counters,
                            time.perf_counter() - start, 0.0 if engine.build.cached else engine.build.seconds,
                            self.head_start)

    def _pack(self, rows: slice) -> None:
        try:
            self.frag[rows] = pack_fragments(self.stream, self.plan, rows)
        except GbumpError:
            pack_fragments(self.stream, self.plan)   # the same error, naming the fragment's index in the stream
            raise
        if self.head is None and self.run is not None:
            self.run.feed(rows.stop)


def _pieces(n: int):
    """Slices that cover 0..n-1: a small first one, then each twice the last up to the largest."""
    start, size = 0, _FIRST_PIECE
    while start < n:
        yield slice(start, min(start + size, n))
        start, size = start + size, min(2 * size, _LARGEST_PIECE)


_ENGINES: dict = {}


def run(stream: FragmentStream, stall_seed: int | None = None, stall_prob: float = 0.0,
        *, stalls: StallPattern | None = None) -> EngineResult:
    """Run ``stream`` on the Verilator engine of its configuration (built once per process)."""
    engine = _ENGINES.get(stream.cfg)
    if engine is None:
        engine = _ENGINES[stream.cfg] = VerilatorEngine(stream.cfg)
    return engine.run(stream, stall_seed, stall_prob, stalls=stalls)
