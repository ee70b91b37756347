"""Attributes at fragments: screen-linear and perspective-correct, span by span.

Along a span every edge function grows by a constant per pixel, so any
screen-linear attribute, and the numerator and denominator of any
perspective-correct one, is a span's value plus a constant step per pixel.
These functions evaluate that once per span and expand it to the
fragments, which costs a few array passes per fragment.
"""

from __future__ import annotations

import numpy as np

from gbump.model.pipeline.raster import Fragments, Setup, Spans

__all__ = ["span_edges", "screen_linear", "linear_spans", "linear_attribute", "perspective_spans",
           "perspective_attribute", "divided"]


def span_edges(setup: Setup, spans: Spans):
    """Edge functions (R, 3) at each span's first pixel centre and their step (R, 3) per pixel."""
    s, h, p = setup, setup.half, spans.piece
    xc = ((2 * spans.x0 + 1) * h)[:, None]
    yc = ((2 * spans.y + 1) * h)[:, None]
    start = s.edge_a[p] * xc + s.edge_b[p] * yc + s.edge_c[p]
    return start.astype(np.float64), (2 * h * s.edge_a[p]).astype(np.float64)


def _expand(frags: Fragments, spans: Spans, start, step):
    """Per fragment, component-major (C, N): ``start[row] + (x − x0[row]) · step[row]``."""
    offset = (frags.x - spans.x0.take(frags.row)).astype(np.float64)
    start, step = np.ascontiguousarray(start.T), np.ascontiguousarray(step.T)
    out = np.empty((len(start), len(frags.x)))
    for c in range(len(start)):
        np.multiply(step[c].take(frags.row), offset, out=out[c])
        out[c] += start[c].take(frags.row)
    return out


def linear_spans(setup: Setup, spans: Spans, corner_values, edges=None):
    """The screen-linear attribute's value (R, C) at each span's first pixel centre and its step
    (R, C) per pixel along x; ``corner_values`` (S, 3, C)."""
    f0, df = edges if edges is not None else span_edges(setup, spans)
    values = corner_values[spans.piece]
    area = setup.area[spans.piece].astype(np.float64)[:, None]
    return _weighted(f0, values) / area, _weighted(df, values) / area


def linear_attribute(setup: Setup, spans: Spans, frags: Fragments, corner_values, edges=None):
    """Σ_k λ_k · value_k (N, C), λ the window-space barycentrics; ``corner_values`` (S, 3, C)."""
    return _expand(frags, spans, *linear_spans(setup, spans, corner_values, edges)).T


def perspective_spans(setup: Setup, spans: Spans, corner_values, edges=None):
    """``(start, step, divide)``: per span (R, C'), what :func:`perspective_attribute` expands
    along x; with ``divide`` the last column is the denominator the others are divided by,
    without it (equal w at every corner) the columns are the screen-linear values."""
    if screen_linear(setup):
        return (*linear_spans(setup, spans, corner_values, edges), False)
    f0, df = edges if edges is not None else span_edges(setup, spans)
    inv_w = 1.0 / setup.w[spans.piece]
    values = np.concatenate([corner_values[spans.piece], np.ones((len(spans.piece), 3, 1))], axis=2)
    return _weighted(f0 * inv_w, values), _weighted(df * inv_w, values), True


def screen_linear(setup: Setup) -> bool:
    """Every piece has equal w at its corners (an orthographic view): the perspective-correct
    value is the screen-linear one."""
    return bool(np.all(setup.w == setup.w[:, :1]))


def _weighted(weights, values):
    """``Σ_k weights[r, k] · values[r, k, c]`` (R, C), summed k = 0, 1, 2 in this order, each
    step rounded: the order the span kernel (``span_kernel.c``) sums in."""
    out = weights[:, 0, None] * values[:, 0]
    out += weights[:, 1, None] * values[:, 1]
    out += weights[:, 2, None] * values[:, 2]
    return out


def perspective_attribute(setup: Setup, spans: Spans, frags: Fragments, corner_values, edges=None):
    """The perspective-correct interpolation (N, C) of ``corner_values`` (S, 3, C).

    ``Σ_k (λ_k/w_k) value_k / Σ_k (λ_k/w_k)``: the value linear over the
    triangle in eye space, at the pixel centre. Where every piece has equal
    w at its corners (orthographic views) that is the screen-linear value.
    """
    start, step, divide = perspective_spans(setup, spans, corner_values, edges)
    return divided(_expand(frags, spans, start, step), divide)


def divided(out, divide: bool):
    """(N, C) from the expanded (C', N) of :func:`perspective_spans`."""
    return (out[:-1] / out[-1]).T if divide else out.T
