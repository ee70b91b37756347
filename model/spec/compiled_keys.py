"""The palette's unit normals and their sort keys compiled: ``keys_kernel.c``.

``unit_keys_compiled(rows, bits)`` returns exactly what ``_unit_keys(rows,
bits)`` in ``palette.py`` (the specification) returns, or None where no C
compiler is at hand or a row cannot be made unit (a row of zeros). NumPy's
steps are eight passes over a map's rows, each writing an array of its own
(1.4 s of a 4096² map's 16.7 M normals); the kernel makes one and writes two
arrays.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from gbump.model.compiled import Kernel

__all__ = ["unit_keys_compiled", "SOURCE"]

SOURCE = Path(__file__).with_name("keys_kernel.c")


class _Keys(ctypes.Structure):
    # The twin of `struct gbump_keys` in keys_kernel.c.
    _fields_ = [("n", ctypes.c_int64), ("bits", ctypes.c_int64), ("rows", ctypes.c_void_p),
                ("points", ctypes.c_void_p), ("packed", ctypes.c_void_p)]


_KERNEL = Kernel(SOURCE, "gbump_keys", _Keys)


def unit_keys_compiled(rows: np.ndarray, bits: int):
    """``(points, packed)`` of the (n, 3) float64 ``rows``, or None."""
    entry = _KERNEL.entry()
    if entry is None:
        return None
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    points = np.empty_like(rows)
    packed = np.empty(len(rows), np.uint64)
    record = _Keys(n=len(rows), bits=bits, rows=rows.ctypes.data, points=points.ctypes.data,
                   packed=packed.ctypes.data)
    if entry(ctypes.byref(record)) != 0:
        return None
    return points, packed
