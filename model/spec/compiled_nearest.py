"""The palette's nearest-entry search compiled: ``nearest_kernel.c``.

``nearest_compiled(centres, points, apart, grid, margin)`` returns each
point's best entry, its lead and its dot product as ``_nearest_by_cells`` in
``palette.py`` (the specification) finds them, with leads that may round
otherwise by 1e-16, or None where no C compiler is at hand. NumPy's search is
a dozen passes over the points and a gather of each point's candidates (10 s
of a 4096² mexican-hat map's 16.7 M distinct normals); the kernel reads each
point three times.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from gbump.model.compiled import Kernel

__all__ = ["nearest_compiled", "SOURCE"]

SOURCE = Path(__file__).with_name("nearest_kernel.c")


class _Nearest(ctypes.Structure):
    # The twin of `struct gbump_nearest` in nearest_kernel.c.
    _fields_ = [("n", ctypes.c_int64), ("points", ctypes.c_void_p), ("entries", ctypes.c_int64),
                ("centres", ctypes.c_void_p), ("apart", ctypes.c_void_p), ("grid", ctypes.c_int64),
                ("margin", ctypes.c_double), ("best", ctypes.c_void_p), ("lead", ctypes.c_void_p),
                ("dot", ctypes.c_void_p), ("cell", ctypes.c_void_p)]


_KERNEL = Kernel(SOURCE, "gbump_nearest", _Nearest)


def nearest_compiled(centres: np.ndarray, points: np.ndarray, apart: np.ndarray, grid: int, margin: float):
    """``(best, lead, dot)`` of the unit (n, 3) ``points`` against the (P, 3) ``centres``, or None."""
    entry = _KERNEL.entry()
    if entry is None or len(points) == 0 or len(points) >= 1 << 31 or 2 * grid * grid >= 1 << 31:
        return None
    points = np.ascontiguousarray(points, dtype=np.float64)
    centres = np.ascontiguousarray(centres, dtype=np.float64)
    apart = np.ascontiguousarray(apart, dtype=np.float64)
    best = np.empty(len(points), np.int64)
    lead = np.empty(len(points))
    dot = np.empty(len(points))
    cell = np.empty(len(points), np.int32)
    record = _Nearest(n=len(points), points=points.ctypes.data, entries=len(centres), centres=centres.ctypes.data,
                      apart=apart.ctypes.data, grid=grid, margin=margin, best=best.ctypes.data,
                      lead=lead.ctypes.data, dot=dot.ctypes.data, cell=cell.ctypes.data)
    if entry(ctypes.byref(record)) != 0:
        return None
    return best.astype(np.intp, copy=False), lead, dot
