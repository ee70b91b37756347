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
from gbump.model.pipeline.color_dda import dda_rows
from gbump.model.pipeline.interpolate import divided, perspective_spans

__all__ = ["shown_spans", "SOURCE"]

SOURCE = Path(__file__).with_name("span_kernel.c")
_P = ctypes.c_void_p


class _Spans(ctypes.Structure):
    # The twin of `GbumpSpans` in span_kernel.c.
    _fields_ = ([(name, ctypes.c_int64) for name in ("n_spans", "width", "comps", "frac_bits", "color_max",
                                                     "capacity")]
                + [(name, _P) for name in ("piece", "y", "x0", "x1", "owner", "start", "step", "dda_start",
                                           "dda_step", "row", "x", "pix", "values", "gouraud")]
                + [("count", ctypes.c_int64)])


_KERNEL = Kernel(SOURCE, "gbump_spans", _Spans)


def shown_spans(scan, spans, owner, dda, edges):
    """``(row, x, pix, uv (N, 2), gouraud (N, 3))`` of the spans' shown fragments, or None."""
    entry = _KERNEL.entry()
    if entry is None:
        return None
    cfg = scan.cfg
    start, step, divide = perspective_spans(scan.setup, spans, scan.corner_uv, edges)
    dda_start, dda_step = dda_rows(scan.setup, spans, dda)
    columns = [np.ascontiguousarray(a, dtype=np.int64) for a in (spans.piece, spans.y, spans.x0, spans.x1)]
    start, step = np.ascontiguousarray(start.T), np.ascontiguousarray(step.T)
    capacity = int((columns[3] - columns[2] + 1).sum())
    row, x, pix = (np.empty(capacity, np.int64) for _ in range(3))
    values = np.empty((len(start), capacity))
    gouraud = np.empty((3, capacity), np.int64)
    arrays = (*columns, np.ascontiguousarray(owner, dtype=np.int32), start, step, dda_start, dda_step,
              row, x, pix, values, gouraud)
    run = _Spans(len(spans.piece), scan.size[0], len(start), cfg.color_dda_frac_bits, cfg.color_max, capacity,
                 *(a.ctypes.data for a in arrays))
    if entry(ctypes.byref(run)):
        raise RuntimeError("span kernel: more shown fragments than the spans' pixels")
    n = run.count
    return row[:n], x[:n], pix[:n], divided(values[:, :n], divide), gouraud[:, :n].T
