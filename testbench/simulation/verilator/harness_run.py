"""One run of the compiled harness through ctypes, without NumPy.

:class:`Run` is the twin of ``struct GbumpRun`` in ``harness.cpp``; :class:`HarnessRun`
runs one on a thread of its own (the ctypes call releases the GIL). The engine
(``engine.py``) fills a run from NumPy arrays; the head start of a repeated
co-simulation (``head_start.py``) fills one from a cached file before NumPy is loaded,
which is why this module imports neither.
"""

from __future__ import annotations

import ctypes
import threading
import time
from pathlib import Path

__all__ = ["ARRAYS", "run_type", "load_library", "layout", "HarnessRun"]

U32, U8, I64 = (ctypes.POINTER(t) for t in (ctypes.c_uint32, ctypes.c_uint8, ctypes.c_int64))
# The run's input arrays (their pointer types, and what they hold), by their field names in
# `struct GbumpRun`.
ARRAYS = {"frag_words": (U32, "fragment words"), "first": (U8, "first fragments"), "state_words": (U32, "state words"),
          "load_at": (I64, "table loads"), "load_power": (I64, "table loads"), "load_palette": (I64, "table loads"),
          "power_words": (U32, "power tables"), "palette_words": (U32, "palettes")}
# gbump_layout's numbers: state, fragment and colour words, power entries and words, palette
# entries and words, counters.
LAYOUT = 8

_TYPES: dict = {}


def run_type(counters: int) -> type:
    """The ``struct GbumpRun`` of a harness with ``counters`` counters."""
    if counters not in _TYPES:
        u64 = ctypes.c_uint64
        fields = [("n_frags", u64), ("n_states", u64), ("n_loads", u64),
                  *((name, ARRAYS[name][0]) for name in ("frag_words", "first", "state_words", "load_at", "load_power",
                                                      "load_palette", "power_words", "palette_words")),
                  ("stall_seed", u64), ("input_threshold", u64), ("output_threshold", u64), ("watchdog", u64),
                  ("color_words", U32), ("counters", u64 * counters),
                  ("frags_ready", u64), ("cancelled", u64), ("colors_done", u64), ("finished", u64)]
        _TYPES[counters] = type("Run", (ctypes.Structure,), {"_fields_": fields})
    return _TYPES[counters]


def load_library(path: Path) -> ctypes.CDLL:
    """The harness library at ``path``, its entry points typed."""
    lib = ctypes.CDLL(str(path))
    ref = ctypes.c_void_p   # a pointer to a Run of whichever type
    for name, args, result in (("gbump_run", [ref], ctypes.c_int), ("gbump_stalls", None, None),
                               ("gbump_feed", [ref, ctypes.c_uint64], None), ("gbump_cancel", [ref], None),
                               ("gbump_wait_colors", [ref, ctypes.c_uint64], ctypes.c_uint64),
                               ("gbump_layout", [ctypes.POINTER(ctypes.c_uint64)], None),
                               ("gbump_direct_schedule", [], ctypes.c_int)):
        function = getattr(lib, name)
        if args is not None:
            function.argtypes = args
        function.restype = result
    return lib


def layout(lib: ctypes.CDLL) -> list[int]:
    """The word counts and counters the library was built for (gbump_layout)."""
    out = (ctypes.c_uint64 * LAYOUT)()
    lib.gbump_layout(out)
    return list(out)


class HarnessRun:
    """``gbump_run`` of one filled :func:`run_type` record, on a thread of its own.

    ``keep`` holds whatever the record's pointers point into, for as long as the run lives.
    """

    def __init__(self, lib: ctypes.CDLL, record, keep=()):
        self.lib, self.record, self.keep = lib, record, keep
        self.status: list[int] = []
        self.started = 0.0
        self.thread = threading.Thread(target=self._go, name="gbump-verilator", daemon=True)

    @property
    def address(self) -> int:
        return ctypes.addressof(self.record)

    def start(self) -> HarnessRun:
        self.started = time.perf_counter()
        self.thread.start()
        return self

    def _go(self) -> None:
        self.status.append(self.lib.gbump_run(self.address))

    def feed(self, ready: int) -> None:
        """Fragments 0..ready-1 are packed."""
        self.lib.gbump_feed(self.address, ready)

    def wait_colors(self, n: int) -> int:
        """Colours written so far, once at least ``n`` or the run has returned."""
        return self.lib.gbump_wait_colors(self.address, n)

    def stop(self) -> None:
        """End the run (a cancelled one returns within 4,096 cycles) and wait for it."""
        if self.thread.ident is not None:
            self.lib.gbump_cancel(self.address)
            self.thread.join()

    def join(self) -> int:
        """The run's status, once it has returned; the record's ``finished`` is set then."""
        self.thread.join()
        return self.status[0]
