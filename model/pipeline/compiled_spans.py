"""The shown fragments of a shading part and their attributes, compiled (``span_kernel.c``).

:func:`shown_spans` gives what the NumPy steps of ``visible.py`` give for a
run of spans: the fragments whose pixel's last writer is their span's piece,
in the rasterizer's order, with their perspective-correct texture
coordinates (``interpolate.perspective_attribute``) and Gouraud codes
(``color_dda.dda_colors``), bit for bit; it keeps none of the per-pixel
temporaries those passes make. None without a C compiler: the caller takes
the NumPy steps.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from gbump.model.compiled import Kernel
from gbump.model.pipeline.interpolate import divided, screen_linear

__all__ = ["shown_spans", "pieces", "SOURCE"]

SOURCE = Path(__file__).with_name("span_kernel.c")
_P = ctypes.c_void_p


class _Spans(ctypes.Structure):
    # The twin of `GbumpSpans` in span_kernel.c.
    _fields_ = ([(name, ctypes.c_int64) for name in ("n_spans", "width", "comps", "frac_bits", "color_max",
                                                     "capacity")]
                + [(name, _P) for name in ("piece", "y", "x0", "x1", "owner")]
                + [("mode", ctypes.c_int64), ("half", ctypes.c_int64)]
                + [(name, _P) for name in ("edge_a", "edge_b", "edge_c", "corner", "area", "w", "px0", "py0",
                                           "dda_start", "dda_gx", "dda_gy", "row", "x", "pix", "values", "gouraud")]
                + [("count", ctypes.c_int64)])


_KERNEL = Kernel(SOURCE, "gbump_spans", _Spans)
_LINEAR, _PERSPECTIVE = 1, 2


def pieces(scan):
    """What the kernel reads of every piece of ``scan``, made once a frame: (mode, arrays)."""
    setup = scan.setup
    as_float = (lambda a: np.ascontiguousarray(a, dtype=np.float64))
    as_int = (lambda a: np.ascontiguousarray(a, dtype=np.int64))
    return (_LINEAR if screen_linear(setup) else _PERSPECTIVE,
            (*(as_int(e) for e in (setup.edge_a, setup.edge_b, setup.edge_c)), as_float(scan.corner_uv),
             as_float(setup.area), as_float(setup.w), as_int(setup.px0), as_int(setup.py0)))


def shown_spans(scan, spans, owner, dda, made=None):
    """``(row, x, pix, uv (N, 2), gouraud (N, 3))`` of the spans' shown fragments, or None;
    ``made``: :func:`pieces` of ``scan``, if made already (the frame's parts share it)."""
    entry = _KERNEL.entry()
    if entry is None:
        return None
    cfg = scan.cfg
    mode, (edge_a, edge_b, edge_c, corner, area, w, px0, py0) = made or pieces(scan)
    comps = corner.shape[2] + (mode == _PERSPECTIVE)
    columns = [np.ascontiguousarray(a, dtype=np.int64) for a in (spans.piece, spans.y, spans.x0, spans.x1)]
    start, gx, gy = (np.ascontiguousarray(a, dtype=np.int64) for a in dda)
    capacity = int((columns[3] - columns[2] + 1).sum())
    row, x, pix = (np.empty(capacity, np.int64) for _ in range(3))
    values = np.empty((comps, capacity))
    gouraud = np.empty((3, capacity), np.int64)
    arrays = (*columns, np.ascontiguousarray(owner, dtype=np.int32))
    outputs = (edge_a, edge_b, edge_c, corner, area, w, px0, py0, start, gx, gy, row, x, pix, values, gouraud)
    run = _Spans(len(spans.piece), scan.size[0], comps, cfg.color_dda_frac_bits, cfg.color_max, capacity,
                 *(a.ctypes.data for a in arrays), mode, scan.setup.half, *(a.ctypes.data for a in outputs))
    status = entry(ctypes.byref(run))
    if status:
        raise RuntimeError(f"span kernel: status {status} (1: more shown fragments than the spans' pixels, "
                           "2: too many attribute components)")
    n = run.count
    return row[:n], x[:n], pix[:n], divided(values[:, :n], mode == _PERSPECTIVE), gouraud[:, :n].T
