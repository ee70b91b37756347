"""The Gouraud colour DDA: screen-linear colour in fixed point, as a rasterizer steps it.

Per piece and channel, with ``F = cfg.color_dda_frac_bits`` and colour codes
scaled by ``2**F``:

1. corner colours ``C_k = round(c_k · color_max · 2**F)``;
2. per-pixel gradients ``G_x, G_y``: the plane through the three ``C_k``,
   differentiated, times one pixel, rounded to integers;
3. the start value ``C_s``: the plane at the centre of the piece's first
   pixel (top-left of its clamped bounding box), rounded;
4. at pixel (x, y): ``C = C_s + (x − x_s)·G_x + (y − y_s)·G_y``, exact in
   integers (what stepping x and y by additions gives), then the code
   ``min(round(max(C, 0) / 2**F), color_max)``.

All roundings are half up. ``docs/numerics.md`` ("Colour DDA") bounds the
difference from the exact screen-linear interpolation; ``model/spec/bounds.py``
``dda_error_bound`` is that bound as a number.
"""

from __future__ import annotations

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.fixedpoint import round_shift
from gbump.model.pipeline.raster import Fragments, Setup, Spans

__all__ = ["dda_setup", "dda_colors", "dda_max_steps"]


def dda_setup(cfg: EngineConfig, setup: Setup, corner_colors):
    """Start values and gradients (each (S, 3) int64) from corner colours (S, 3, 3) in [0, 1]."""
    scale = cfg.color_max * float(1 << cfg.color_dda_frac_bits)
    codes = np.floor(corner_colors * scale + 0.5)
    area = setup.area.astype(np.float64)[:, None]
    # Edge k is opposite corner k: its coefficients weight corner k in the plane's gradient.
    ddx = np.einsum("skc,sk->sc", codes, setup.edge_a) / area
    ddy = np.einsum("skc,sk->sc", codes, setup.edge_b) / area
    pixel = 2 * setup.half
    gx = np.floor(ddx * pixel + 0.5).astype(np.int64)
    gy = np.floor(ddy * pixel + 0.5).astype(np.int64)
    xs = ((2 * setup.px0 + 1) * setup.half - setup.x[:, 0]).astype(np.float64)[:, None]
    ys = ((2 * setup.py0 + 1) * setup.half - setup.y[:, 0]).astype(np.float64)[:, None]
    start = np.floor(codes[:, 0] + ddx * xs + ddy * ys + 0.5).astype(np.int64)
    return start, gx, gy


def dda_max_steps(setup: Setup, spans: Spans) -> int:
    """The largest ``(x − x_s) + (y − y_s)`` over every span's last pixel: no fragment
    of the frame is farther from its start pixel (the DDA's longest walk)."""
    if not len(spans.piece):
        return 0
    p = spans.piece
    return int(((spans.x1 - setup.px0[p]) + (spans.y - setup.py0[p])).max())


def dda_colors(cfg: EngineConfig, setup: Setup, spans: Spans, frags: Fragments, dda) -> np.ndarray:
    """Gouraud colour codes (N, 3) of the fragments: per span its start, then x steps."""
    start, gx, gy = dda
    p = spans.piece
    row_start = start[p] + (spans.x0 - setup.px0[p])[:, None] * gx[p] + (spans.y - setup.py0[p])[:, None] * gy[p]
    row_start, row_gx = np.ascontiguousarray(row_start.T), np.ascontiguousarray(gx[p].T)
    offset = frags.x - spans.x0.take(frags.row)
    value = np.empty((3, len(frags.x)), dtype=np.int64)
    for c in range(3):
        np.multiply(row_gx[c].take(frags.row), offset, out=value[c])
        value[c] += row_start[c].take(frags.row)
    np.maximum(value, 0, out=value)
    return np.minimum(round_shift(value, cfg.color_dda_frac_bits), cfg.color_max).T
