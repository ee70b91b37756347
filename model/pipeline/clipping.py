"""Homogeneous clipping of triangles, vectorized: near, far and a guard band.

A clipped piece of a triangle is described by barycentric *weights* over its
source triangle's three vertices (one row per piece vertex), so every vertex
attribute of a piece is the same weighted sum of the source's attributes as
its clip-space position is. Pieces keep the source's winding and follow
their source in triangle order.

The guard band (±``GUARD`` in normalized device coordinates) only bounds the
window coordinates so that the rasterizer's integer edge functions cannot
overflow; it cuts triangles far outside the viewport and changes no pixel.
"""

from __future__ import annotations

import numpy as np

__all__ = ["GUARD", "clip_triangles"]

GUARD = 4.0

# Planes a with a·(x, y, z, w) >= 0 inside: near, far, then the guard band.
_PLANES = np.array([
    [0, 0, 1, 1], [0, 0, -1, 1],
    [1, 0, 0, GUARD], [-1, 0, 0, GUARD], [0, 1, 0, GUARD], [0, -1, 0, GUARD],
], dtype=np.float64)


def clip_triangles(corners):
    """Clip triangles given by their corners' clip coordinates (T, 3, 4).

    Returns ``(source, weights, outside, crossing)``: the source index (S,)
    and weights (S, 3, 3) of each piece, ordered by source, and the masks (T,)
    of the triangles that lie wholly outside one plane (dropped) and of those
    that were cut (the others keep identity weights).
    """
    outside, crossing = _plane_sides(corners)
    whole = ~outside & ~crossing
    src = np.flatnonzero(crossing)
    weights = np.broadcast_to(np.eye(3), (len(src), 3, 3)).copy()
    for plane in _PLANES:
        if not len(src):
            break
        dist = np.einsum("skj,sjc,c->sk", weights, corners[src], plane)
        src, weights = _clip_plane(src, weights, dist)
    if not len(src):
        whole_src = np.flatnonzero(whole)
        return whole_src, np.broadcast_to(np.eye(3), (len(whole_src), 3, 3)), outside, crossing
    src = np.concatenate([np.flatnonzero(whole), src])
    weights = np.concatenate([np.broadcast_to(np.eye(3), (int(whole.sum()), 3, 3)), weights])
    order = np.argsort(src, kind="stable")
    return src[order], weights[order], outside, crossing


def _plane_sides(corners):
    """(T,) whether a triangle lies wholly below one plane, and whether any corner lies below any.

    Each plane's distance has two non-zero terms (the guard band's ``GUARD·w``
    is exact, a power of two), so the sum is one rounding whatever the order
    of the terms: the same number as the plane's dot product with the corner.
    """
    x, y, z, w = (corners[..., i] for i in range(4))
    guard = GUARD * w
    outside = np.zeros(len(corners), bool)
    touched = np.zeros(len(corners), bool)
    for distance in (z + w, w - z, x + guard, guard - x, y + guard, guard - y):
        # Column by column: NumPy's reduction along an axis of three takes five times as long.
        first, second, third = (distance < 0).T          # each (T,): one corner of every triangle
        outside |= first & second & third
        touched |= first | second | third
    return outside, ~outside & touched


def _lerp(weights, dist, rows, a, b):
    wa, wb = weights[rows, a], weights[rows, b]
    da, db = dist[rows, a], dist[rows, b]
    t = (da / (da - db))[:, None]
    return wa + t * (wb - wa)


def _clip_plane(src, weights, dist):
    inside = dist >= 0
    n_in = inside.sum(axis=1)
    keep = n_in == 3
    parts_src, parts_w = [src[keep]], [weights[keep]]
    # One corner inside: the triangle shrinks to that corner and two edge points.
    rows = np.flatnonzero(n_in == 1)
    if len(rows):
        i0 = np.argmax(inside[rows], axis=1)
        i1, i2 = (i0 + 1) % 3, (i0 + 2) % 3
        v0 = weights[rows, i0]
        parts_src.append(src[rows])
        parts_w.append(np.stack([v0, _lerp(weights, dist, rows, i0, i1), _lerp(weights, dist, rows, i0, i2)], 1))
    # Two corners inside: a quad, split into two triangles that keep the winding.
    rows = np.flatnonzero(n_in == 2)
    if len(rows):
        o = np.argmin(inside[rows], axis=1)
        i1, i2 = (o + 1) % 3, (o + 2) % 3
        p01, p02 = _lerp(weights, dist, rows, o, i1), _lerp(weights, dist, rows, o, i2)
        v1, v2 = weights[rows, i1], weights[rows, i2]
        parts_src += [src[rows], src[rows]]
        parts_w += [np.stack([p01, v1, v2], 1), np.stack([p01, v2, p02], 1)]
    out_src = np.concatenate(parts_src)
    out_w = np.concatenate(parts_w)
    order = np.argsort(out_src, kind="stable")
    return out_src[order], out_w[order]
