"""One round of the palette's grouping of equal rows compiled: ``group_kernel.c``.

``group_round_compiled(bits, salt)`` returns exactly what ``_group_round(bits,
salt)`` in ``palette.py`` (the specification) returns, or None where no C
compiler is at hand. A 4096² map's round is a dozen NumPy passes over 16.7 M
rows, five of them random gathers through a table of 2^25 slots, bound by the
memory's latency (2.3 to 3.2 s of a 5 s palette build); the kernel makes
four passes, with several of the table's slots fetched at once. Built on first use by the system's
C compiler and loaded with ctypes (``gbump.model.compiled``).
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from gbump.model.compiled import Kernel

__all__ = ["group_round_compiled", "SOURCE"]

SOURCE = Path(__file__).with_name("group_kernel.c")


class _Round(ctypes.Structure):
    # The twin of `struct gbump_group_round` in group_kernel.c.
    _fields_ = [("n", ctypes.c_int64), ("slots", ctypes.c_int64), ("salt", ctypes.c_uint64),
                ("rows", ctypes.c_void_p), ("owner", ctypes.c_void_p), ("group", ctypes.c_void_p),
                ("first", ctypes.c_void_p), ("groups", ctypes.c_int64)]


_KERNEL = Kernel(SOURCE, "gbump_group_round", _Round)


def group_round_compiled(bits: np.ndarray, salt: int, slots: int):
    """``(first, group)`` of one round over the (n, 3) contiguous uint64 ``bits``, or None."""
    entry = _KERNEL.entry()
    if entry is None or bits.ndim != 2 or bits.shape[1] != 3:
        return None
    bits = np.ascontiguousarray(bits, dtype=np.uint64)
    n = len(bits)
    owner = np.empty(slots, np.int64)
    group = np.empty(n, np.int64)
    first = np.empty(n, np.int64)
    record = _Round(n=n, slots=slots, salt=salt & ((1 << 64) - 1), rows=bits.ctypes.data, owner=owner.ctypes.data,
                    group=group.ctypes.data, first=first.ctypes.data)
    entry(ctypes.byref(record))
    return first[:record.groups].copy(), group
