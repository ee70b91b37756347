"""A band of a frame rasterized against its depth buffer, compiled (``raster_kernel.c``).

:func:`raster_band` gives what the NumPy band of ``visible._last_writers``
gives: the depth buffer and each pixel's last writer, written in place, the
stream's fragments per input triangle, the colour DDA's longest walk, and
the spans the shading walks (those that hold a passing fragment; the
others cannot show). NumPy makes each batch's fragments as arrays and finds
the early test's survivors with a sort and running minima, the most work
of a frame (200 ms of CPU of a 1024² torus's 700); the kernel tests one
fragment after the other, in the same order. None without a C compiler:
the caller takes the NumPy batches.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from gbump.model.compiled import Kernel
from gbump.model.pipeline.raster import Spans, depth_slopes

__all__ = ["raster_band", "raster_pieces", "SOURCE"]

SOURCE = Path(__file__).with_name("raster_kernel.c")
_P, _I = ctypes.c_void_p, ctypes.c_int64


class _Raster(ctypes.Structure):
    # The twin of `struct gbump_raster` in raster_kernel.c.
    _fields_ = ([("pieces", _I)] + [(name, _P) for name in ("px0", "px1", "py0", "py1")]
                + [("row0", _I), ("row1", _I)] + [(name, _P) for name in ("edge_a", "edge_b", "edge_c", "bias")]
                + [("half", _I)] + [(name, _P) for name in ("x", "y", "z", "dzdx", "dzdy")]
                + [("top", _I), ("width", _I), ("wide", _I), ("zbuf", _P), ("owner", _P), ("source", _P),
                   ("per_source", _P), ("capacity", _I)]
                + [(name, _P) for name in ("span_piece", "span_y", "span_x0", "span_x1")]
                + [("spans", _I), ("steps", _I)])


_KERNEL = Kernel(SOURCE, "gbump_raster", _Raster)


def raster_pieces(setup):
    """What the kernel reads of every piece, made once a frame (its bands share it)."""
    as_int = (lambda a: np.ascontiguousarray(a, dtype=np.int64))
    dzdx, dzdy = depth_slopes(setup)
    return ([as_int(getattr(setup, name)) for name in ("px0", "px1", "py0", "py1", "edge_a", "edge_b", "edge_c",
                                                       "bias", "x", "y", "source")]
            + [np.ascontiguousarray(a, dtype=np.float64) for a in (setup.z, dzdx, dzdy)])


def raster_band(scan, zbuf, owner, rows, per_source, made):
    """``(steps, spans)`` of rows ``rows`` = (first, stop) of ``scan``'s frame, with ``zbuf``,
    ``owner`` and ``per_source`` updated in place; or None (no compiler). ``made`` is
    :func:`raster_pieces` of the scan's set-up."""
    entry = _KERNEL.entry()
    if entry is None or owner.dtype != np.int32 or zbuf.dtype not in (np.uint32, np.int64):
        return None
    setup, cfg = scan.setup, scan.cfg
    px0, px1, py0, py1, edge_a, edge_b, edge_c, bias, x, y, source, z, dzdx, dzdy = made
    capacity = int(np.maximum(np.minimum(py1, rows[1] - 1) - np.maximum(py0, rows[0]) + 1, 0).sum())
    out = [np.empty(capacity, np.int64) for _ in range(4)]
    record = _Raster(pieces=len(px0), px0=px0.ctypes.data, px1=px1.ctypes.data, py0=py0.ctypes.data,
                     py1=py1.ctypes.data, row0=rows[0], row1=rows[1], edge_a=edge_a.ctypes.data,
                     edge_b=edge_b.ctypes.data, edge_c=edge_c.ctypes.data, bias=bias.ctypes.data,
                     half=setup.half, x=x.ctypes.data, y=y.ctypes.data, z=z.ctypes.data, dzdx=dzdx.ctypes.data,
                     dzdy=dzdy.ctypes.data, top=(1 << cfg.depth_bits) - 1, width=scan.size[0],
                     wide=int(zbuf.dtype == np.int64), zbuf=zbuf.ctypes.data, owner=owner.ctypes.data,
                     source=source.ctypes.data, per_source=per_source.ctypes.data, capacity=capacity,
                     span_piece=out[0].ctypes.data, span_y=out[1].ctypes.data, span_x0=out[2].ctypes.data,
                     span_x1=out[3].ctypes.data)
    if entry(ctypes.byref(record)) != 0:
        raise RuntimeError("raster kernel: more spans than rows")   # cannot happen: capacity counts every row
    n = record.spans
    return record.steps, Spans(*(a[:n].copy() for a in out))
