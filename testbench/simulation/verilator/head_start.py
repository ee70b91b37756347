"""A repeated co-simulation's RTL run, started before the command has loaded the model.

The RTL's run needs only the compiled library and the packed words. The command needs
a third of a second (Python's imports, NumPy, the model's cached stream) before it can
pack them, while a core stands idle. So ``gbump`` calls :func:`start` before anything
else: when the same command words ran in the same folder before, the words that run
packed are in the cache (:func:`remember`), and they start on the library at once, on a
thread of their own, while the command loads.

The start is a guess, and the engine checks it. It takes the run over (:func:`claim`)
only if it is the very run it would have started: the same library, the same numbers,
the same words, every word compared (the fragments' while the run goes on). Otherwise
the run is stopped and the engine's own starts. The cache saves time; it never changes
a result.

A file holds ``MAGIC``, the length of a JSON header and the header (the library, its
size and time, its layout, the run's numbers and where each array lies) in its first
4 KiB, then the arrays, each at a multiple of 64 bytes.
"""

from __future__ import annotations

import atexit
import ctypes
import hashlib
import json
import mmap
import os
import sys
from pathlib import Path

from gbump.model import cache
from gbump.testbench.simulation.verilator import harness_run

__all__ = ["start", "claim", "refuse", "remember", "discard"]

_RUNS = cache.DiskCache("runs", 1 << 30, suffix=".run")
MAGIC = b"GBUMPRUN"
_ALIGN, _DATA = 64, 4096

_words: list | None = None   # the command's words, once start() has seen them
_started = None              # the run start() began, until claimed or refused

def _key(words) -> str:
    return hashlib.sha256(json.dumps([list(words), os.getcwd(), sys.executable]).encode()).hexdigest()


def _stat(path: Path) -> list[int]:
    s = path.stat()
    return [s.st_size, s.st_mtime_ns]


def start(words) -> None:
    """Start the run cached for the command ``words``, if there is one (never fails)."""
    global _words, _started
    _words = list(words)
    try:
        _started = _Started(_RUNS.path(_key(_words)))
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        _started = None   # nothing cached for these words, or what is there is not usable
        return
    # However the command ends, the run stops before the interpreter frees the mapping it reads.
    atexit.register(discard)


class _Started:
    """A cached run, mapped and running."""

    def __init__(self, path: Path):
        with open(path, "rb") as f:
            # A private mapping: ctypes points into it, and nothing is ever written back.
            self.map = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_COPY)
        if self.map[:len(MAGIC)] != MAGIC:
            raise ValueError("not a run file")
        size = int.from_bytes(self.map[8:16], "little")
        header = json.loads(self.map[16:16 + size])
        self.library = Path(header["library"])
        if _stat(self.library) != header["library_stat"]:
            raise ValueError("the library has changed")
        self.lib = harness_run.load_library(self.library)
        self.layout, self.scalars, self.places = harness_run.layout(self.lib), header["scalars"], header["arrays"]
        if self.layout != header["layout"]:
            raise ValueError("the library's layout has changed")
        self._check_bounds()
        os.utime(path)
        buffers = {name: (ctypes.c_char * max(nbytes, 1)).from_buffer(self.map, offset)
                   for name, (offset, nbytes) in self.places.items()}
        n, color_words = self.scalars["n_frags"], self.layout[2]
        self.colors = (ctypes.c_uint32 * max(n * color_words, 1))()
        pointers = {name: ctypes.cast(buffers[name], kind) for name, (kind, _) in harness_run.ARRAYS.items()}
        record = harness_run.run_type(self.layout[7])(
            **self.scalars, **pointers, color_words=ctypes.cast(self.colors, harness_run.U32), frags_ready=n)
        self.run = harness_run.HarnessRun(self.lib, record, keep=(self.map, buffers, self.colors)).start()

    def _check_bounds(self) -> None:
        """Every array holds what the run's numbers say it does, and every table a load names
        is there: whatever a damaged file holds, the harness reads inside what is mapped."""
        s = self.scalars
        state_words, frag_words, _, power_entries, power_words, palette_entries, palette_words, _ = self.layout
        sizes = {"frag_words": 4 * frag_words * s["n_frags"], "first": s["n_frags"],
                 "state_words": 4 * state_words * s["n_states"],
                 **{name: 8 * s["n_loads"] for name in ("load_at", "load_power", "load_palette")}}
        for name, nbytes in sizes.items():
            if self.places[name][1] != nbytes:
                raise ValueError(f"{name}: {self.places[name][1]} bytes, not {nbytes}")
        for loads, tables, entry_bytes in (("load_power", "power_words", 4 * power_entries * power_words),
                                           ("load_palette", "palette_words", 4 * palette_entries * palette_words)):
            count = self.places[tables][1] // entry_bytes if entry_bytes else 0
            named = self.bytes_of(loads).cast("q")
            if len(named) and (min(named) < -1 or max(named) >= count):
                raise ValueError(f"{loads}: a table that is not there")

    def bytes_of(self, name: str) -> memoryview:
        offset, nbytes = self.places[name]
        return memoryview(self.map)[offset:offset + nbytes]

    def differs(self, library: Path, scalars: dict, arrays: dict) -> str | None:
        """What makes this run another than the one described, or None."""
        if Path(library).resolve() != self.library.resolve():
            return "another library"
        if scalars != self.scalars:
            return "another stream length or stall pattern"
        for name, array in arrays.items():
            if memoryview(array).cast("B") != self.bytes_of(name):
                return f"other {harness_run.ARRAYS[name][1]}"
        return None


def claim(library: Path, scalars: dict, arrays: dict):
    """``(the started run, "taken")`` if it runs ``scalars`` and ``arrays`` (by name; the
    fragments' words may be left out, for the caller to compare as it packs them) on
    ``library``; else ``(None, what became of the head start)``: ``"none"`` when no run was
    started, ``"refused (...)"`` with what differed when one was (it is stopped)."""
    global _started
    started, _started = _started, None
    if started is None:
        return None, "none"
    why = started.differs(library, scalars, arrays)
    if why is not None:
        return None, refuse(started, why)
    return started, "taken"


def refuse(started, why: str) -> str:
    """Stop a started run that is not the one wanted; what to report of it."""
    started.run.stop()
    return f"refused ({why})"


def discard() -> None:
    """Stop a started run nobody claimed (the command ended first)."""
    global _started
    if _started is not None:
        _started.run.stop()
        _started = None


def remember(library: Path, layout: list, scalars: dict, arrays: dict) -> None:
    """Keep a run the command started itself, for the next run of the same words."""
    if _words is None:
        return
    places, end = {}, _DATA
    for name in harness_run.ARRAYS:
        nbytes = memoryview(arrays[name]).nbytes
        places[name] = [end, nbytes]
        end += -(-max(nbytes, 1) // _ALIGN) * _ALIGN
    if end > _RUNS.limit:
        return   # a run larger than the whole cache would only be written to be pruned
    try:
        library_stat = _stat(Path(library))
    except OSError:
        return   # the library is gone: there is nothing to start a next run from
    header = json.dumps({"library": str(library), "library_stat": library_stat, "layout": layout,
                         "scalars": scalars, "arrays": places}).encode()
    if 16 + len(header) > _DATA:
        return

    def fill(f):
        f.write(MAGIC + len(header).to_bytes(8, "little") + header)
        for name in harness_run.ARRAYS:
            f.seek(places[name][0])
            f.write(memoryview(arrays[name]).cast("B"))
        f.truncate(end)

    _RUNS.write(_key(_words), fill)   # a full or read-only disk only costs the next run its head start
