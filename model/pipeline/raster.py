"""The rasterizer: snapped vertices, edge functions with a top-left rule, early depth test.

Window coordinates are snapped to ``cfg.subpixel_bits`` fraction bits and
doubled, so that pixel centres ``(2p + 1)·2**s`` are integers too: every
edge function is then an exact int64. A pixel belongs to a triangle when its
centre is strictly inside all three edges, or on an edge that is a *top*
edge (horizontal, the triangle below it) or a *left* edge (the triangle to
its right), so that a pixel on an edge two triangles share is drawn exactly
once. Coverage is computed as one span per row and triangle, solved exactly
in integers from that same predicate; fragments keep their span (``row``),
so that per-fragment values are a span's value plus steps along x, as a
scan converter computes them.

Depth: window z interpolated linearly, quantized to ``cfg.depth_bits``
(round half up), and tested *early*, in stream order: a fragment enters the
stream only if its depth is less than the depth of every earlier fragment at
its pixel (GL_LESS; the buffer starts beyond the far plane), so the frame
buffer is simply the last write per pixel.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from gbump.model.values import holder
from gbump.model.pipeline.clipping import clip_triangles
from gbump.model.config import EngineConfig

__all__ = ["Setup", "Spans", "Fragments", "setup_triangles", "join_setups", "depth_buffer", "raster_batches",
           "rasterize", "row_bands", "coverage", "span_bounds", "depth_slopes", "window_coords",
           "corner_min", "corner_max"]

_BATCH_AREA = 1 << 21  # candidate pixels per rasterization pass


@holder
class Setup:
    """The drawn pieces (clipped, snapped, front-facing), in stream order.

    Attributes
    ----------
    source : int64 (S,)   index of the input triangle of each piece
    weights : float64 (S, 3, 3)   piece corner k = Σ_i weights[k, i] · source corner i
    clipped : bool (S,)   the piece was cut by a clipping plane (weights are not the identity)
    x, y : int64 (S, 3)   doubled sub-pixel window coordinates
    z, w : float64 (S, 3)   window depth in [0, 1] and clip w of the corners
    edge_a, edge_b, edge_c : int64 (S, 3)   edge k (opposite corner k): f = a·X + b·Y + c
    bias : int64 (S, 3)   0 on top/left edges, 1 elsewhere (a centre is in when f >= bias)
    area : int64 (S,)   twice the area, > 0 (f_0 + f_1 + f_2 = area everywhere)
    px0, px1, py0, py1 : int64 (S,)   pixel bounding box, clamped to the viewport
    half : int   2**subpixel_bits, a pixel centre's offset in doubled units
    """

    source: np.ndarray
    weights: np.ndarray
    clipped: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    w: np.ndarray
    edge_a: np.ndarray
    edge_b: np.ndarray
    edge_c: np.ndarray
    bias: np.ndarray
    area: np.ndarray
    px0: np.ndarray
    px1: np.ndarray
    py0: np.ndarray
    py1: np.ndarray
    half: int


@holder
class Spans:
    """Non-empty spans: ``piece``, pixel row ``y``, first and last pixel ``x0``, ``x1`` (each (R,))."""

    piece: np.ndarray
    y: np.ndarray
    x0: np.ndarray
    x1: np.ndarray


@holder
class Fragments:
    """Fragments that passed the early depth test, in stream order (each (N,))."""

    row: np.ndarray    # index of the fragment's span
    piece: np.ndarray  # index of its piece in the Setup
    x: np.ndarray
    y: np.ndarray
    depth: np.ndarray


def window_coords(clip, width, height):
    """Clip (…, 4) → window x, y (pixels, y down) and depth z in [0, 1]."""
    w = clip[..., 3]
    x = (clip[..., 0] / w + 1) * (width / 2)
    y = (1 - clip[..., 1] / w) * (height / 2)
    z = np.clip((clip[..., 2] / w + 1) / 2, 0.0, 1.0)
    return x, y, z


def setup_triangles(cfg: EngineConfig, clip, triangles, cull, size, stats) -> Setup:
    """Clip, project, snap and orient the triangles; cull back faces where ``cull``.

    ``stats`` receives ``clipped_out`` (wholly outside the view volume),
    ``culled`` (back-facing) and ``zero_area_window`` (no area after snapping),
    each counted per input triangle.
    """
    width, height = size
    corners = clip[triangles]
    source, weights, outside, crossing = clip_triangles(corners)
    clipped = crossing[source]
    pieces = corners[source].copy()
    if clipped.any():
        pieces[clipped] = np.einsum("skj,sjc->skc", weights[clipped], corners[source[clipped]])
    fx, fy, z = window_coords(pieces, width, height)
    scale = 1 << cfg.subpixel_bits
    x = np.floor(fx * scale + 0.5).astype(np.int64) * 2
    y = np.floor(fy * scale + 0.5).astype(np.int64) * 2
    area = (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0]) - (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0])
    back = area < 0
    drop_back = back & cull[source]
    zero = area == 0
    stats["clipped_out"] = int(np.count_nonzero(outside))
    stats["culled"] = _count_sources(source, drop_back, area > 0)
    stats["zero_area_window"] = _count_sources(source, zero, area != 0)
    keep = ~(drop_back | zero)
    source, weights, clipped, x, y, z, w, area, flip = (
        a[keep] for a in (source, weights, clipped, x, y, z, pieces[..., 3], area, back))
    if flip.any():
        # Back faces that are drawn get their winding reversed, so every piece has area > 0.
        swap = np.where(flip[:, None], [0, 2, 1], [0, 1, 2])
        rows = np.arange(len(source))[:, None]
        weights, x, y, z, w = weights[rows, swap], x[rows, swap], y[rows, swap], z[rows, swap], w[rows, swap]
        area = np.abs(area)
    return _edges(source, weights, clipped, x, y, z, w, area, size, scale)


def join_setups(parts: list[Setup]) -> Setup:
    """The pieces of several set-ups of consecutive runs of triangles, in order, as one."""
    if len(parts) == 1:
        return parts[0]
    arrays = {f.name: np.concatenate([getattr(p, f.name) for p in parts])
              for f in dataclasses.fields(Setup) if f.name != "half"}
    return Setup(**arrays, half=parts[0].half)


def _count_sources(source, mask, other):
    """Input triangles with a piece in ``mask`` and no piece in ``other`` (``source`` is sorted)."""
    hit = np.zeros(int(source.max()) + 1 if len(source) else 0, bool)
    hit[source[mask]] = True
    hit[source[other]] = False
    return int(np.count_nonzero(hit))


def _edges(source, weights, clipped, x, y, z, w, area, size, half):
    width, height = size
    a = np.empty_like(x)
    b = np.empty_like(x)
    c = np.empty_like(x)
    bias = np.empty_like(x)
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3   # edge k runs from corner i to corner j
        dy, dx = y[:, j] - y[:, i], x[:, j] - x[:, i]
        a[:, k], b[:, k] = dy, -dx
        c[:, k] = dx * y[:, i] - dy * x[:, i]
        top_left = (dy > 0) | ((dy == 0) & (dx < 0))
        bias[:, k] = np.where(top_left, 0, 1)
    px0 = np.maximum(_ceil_div(corner_min(x) - half, 2 * half), 0)
    px1 = np.minimum((corner_max(x) - half) // (2 * half), width - 1)
    py0 = np.maximum(_ceil_div(corner_min(y) - half, 2 * half), 0)
    py1 = np.minimum((corner_max(y) - half) // (2 * half), height - 1)
    return Setup(source, weights, clipped, x, y, z, w, a, b, c, bias, area, px0, px1, py0, py1, half)


def corner_min(values):
    """The least of each row's three ``values`` (S, 3): column by column, as NumPy's ``min(axis=1)``
    over an axis of three takes over ten times as long."""
    return np.minimum(np.minimum(values[:, 0], values[:, 1]), values[:, 2])


def corner_max(values):
    """The greatest of each row's three ``values`` (S, 3), as :func:`corner_min`."""
    return np.maximum(np.maximum(values[:, 0], values[:, 1]), values[:, 2])


def _ceil_div(n, d):
    return -((-n) // d)


def row_bands(setup: Setup, height: int, count: int) -> list[tuple[int, int]]:
    """``count`` bands (first, stop) of the frame's rows holding about equal shares of the
    pieces' candidate pixels (bounding-box rows × columns), top to bottom."""
    if count <= 1 or height <= 1 or not len(setup.px0):
        return [(0, height)]
    cols = np.maximum(setup.px1 - setup.px0 + 1, 0)
    top, bottom = np.clip(setup.py0, 0, height), np.clip(setup.py1 + 1, 0, height)
    # Each piece adds its width to every row of its box: a difference array, summed.
    per_row = np.cumsum(np.bincount(top, cols, height + 1) - np.bincount(bottom, cols, height + 1))[:height]
    total = np.cumsum(per_row)
    cuts = np.searchsorted(total, total[-1] * np.arange(1, count) / count) + 1
    edges = sorted(set([0, *np.clip(cuts, 1, height - 1).tolist(), height]))
    return list(zip(edges[:-1], edges[1:]))


def depth_buffer(cfg: EngineConfig, size) -> np.ndarray:
    """The frame's depth buffer, every entry beyond the far plane (``2**depth_bits``).

    Four bytes a pixel where the codes fit, so that a 16384² frame's buffer is 1 GiB.
    """
    width, height = size
    dtype = np.uint32 if cfg.depth_bits < 32 else np.int64
    return np.full(width * height, 1 << cfg.depth_bits, dtype=dtype)


def raster_batches(cfg: EngineConfig, setup: Setup, size, zbuf, progress=None, rows=None):
    """Spans and the fragments that pass the early depth test, batch by batch, in stream order.

    Each batch holds about ``_BATCH_AREA`` candidate pixels: consecutive pieces,
    or rows of one piece whose bounding box alone is larger. ``zbuf``
    (:func:`depth_buffer`) is tested and updated in place; a batch's spans index
    ``setup``'s pieces, its fragments' ``row`` its own spans. ``progress``, if
    given, is called as ``progress(done, total)`` (in pieces) after each batch.

    ``rows`` = (first, stop) rasterizes only the pixel rows first … stop − 1: the
    early test at a pixel depends on that pixel's fragments alone, so the
    bands of a frame can be rasterized apart (on several threads, writing
    disjoint parts of ``zbuf``) and give the frame's fragments, band by band.
    """
    width = size[0]
    if rows is not None:
        # Only the bounding boxes' rows are cut: spans, depths and every other
        # per-piece value stay those of the whole piece.
        setup = dataclasses.replace(setup, py0=np.maximum(setup.py0, rows[0]),
                                    py1=np.minimum(setup.py1, rows[1] - 1))
    for piece, py, done in _batch_rows(setup, _BATCH_AREA):
        spans, frags = _raster_rows(cfg, setup, piece, py)
        yield spans, _early_depth(frags, zbuf, width)
        if progress is not None:
            progress(done, len(setup.source))


def rasterize(cfg: EngineConfig, setup: Setup, size, progress=None):
    """Spans and every fragment that passes the early depth test, in stream order.

    ``progress``, if given, is called as ``progress(done, total)`` (in pieces) after each pass.
    """
    span_parts, frag_parts, offset = [], [], 0
    for spans, frags in raster_batches(cfg, setup, size, depth_buffer(cfg, size), progress):
        frags.row += offset
        offset += len(spans.piece)
        span_parts.append(spans)
        frag_parts.append(frags)
    spans = Spans(*(_cat([getattr(p, f) for p in span_parts]) for f in ("piece", "y", "x0", "x1")))
    frags = Fragments(*(_cat([getattr(p, f) for p in frag_parts]) for f in ("row", "piece", "x", "y", "depth")))
    return spans, frags


def coverage(cfg: EngineConfig, setup: Setup, size):
    """Every covered (piece, x, y) before any depth test, in stream order (for tests and tools)."""
    parts = [_raster_rows(cfg, setup, piece, py)[1] for piece, py, _ in _batch_rows(setup, _BATCH_AREA)]
    return tuple(_cat([getattr(p, f) for p in parts]) for f in ("piece", "x", "y"))


def _cat(parts):
    return np.concatenate(parts) if parts else np.zeros(0, np.int64)


def _batches(area):
    """Piece boundaries so that each batch holds about _BATCH_AREA candidate pixels.

    Only a batch's first piece can hold more (the cuts fall where the running
    total passes a multiple of the budget); it then gets a batch of its own.
    """
    total = np.cumsum(area)
    if not len(total):
        return [0, 0]
    cuts = np.searchsorted(total, np.arange(_BATCH_AREA, total[-1], _BATCH_AREA), side="right")
    bounds = sorted(set([0, *cuts.tolist(), len(area)]))
    alone = [a + 1 for a, b in zip(bounds[:-1], bounds[1:]) if b - a > 1 and area[a] > _BATCH_AREA]
    return sorted(set(bounds + alone))


def _batch_rows(setup: Setup, budget):
    """(piece, py, pieces done) of each batch's candidate rows, in stream order."""
    rows = np.maximum(setup.py1 - setup.py0 + 1, 0)
    cols = np.maximum(setup.px1 - setup.px0 + 1, 0)
    area = rows * cols
    bounds = _batches(area)
    for start, stop in zip(bounds[:-1], bounds[1:]):
        if stop - start == 1 and area[start] > budget:
            # One piece larger than a batch: its rows in order, a batch's worth at a time.
            step = max(budget // int(cols[start]), 1)
            for r in range(0, int(rows[start]), step):
                py = setup.py0[start] + np.arange(r, min(r + step, int(rows[start])))
                yield np.full(len(py), start, dtype=np.int64), py, stop
            continue
        count = rows[start:stop]
        piece = np.repeat(np.arange(start, stop), count)
        first = np.cumsum(count) - count
        yield piece, setup.py0[piece] + (np.arange(len(piece)) - np.repeat(first, count)), stop


def span_bounds(setup: Setup, piece, py):
    """First and last covered pixel column of row ``py`` of each ``piece`` (empty where last < first).

    Exact in integers, so any subset of a frame's spans comes out as in the whole frame.
    """
    s, h = setup, setup.half
    yc = (2 * py + 1) * h
    lo, hi = s.px0[piece], s.px1[piece]
    for k in range(3):
        a, bias = s.edge_a[piece, k], s.bias[piece, k]
        kk = s.edge_b[piece, k] * yc + s.edge_c[piece, k]
        # f = a·(2x + 1)·h + kk >= bias, solved for the pixel column x.
        step = 2 * a * h
        pos, neg = a > 0, a < 0
        lo = np.where(pos, np.maximum(lo, _ceil_div(bias - kk - a * h, np.where(pos, step, 1))), lo)
        hi = np.where(neg, np.minimum(hi, (kk - bias + a * h) // np.where(neg, -step, 1)), hi)
        hi = np.where((a == 0) & (kk < bias), lo - 1, hi)
    return lo, hi


def _raster_rows(cfg, setup, piece, py):
    lo, hi = span_bounds(setup, piece, py)
    count = hi - lo + 1
    nonempty = count > 0
    piece, py, lo, count = piece[nonempty], py[nonempty], lo[nonempty], count[nonempty]
    spans = Spans(piece, py, lo, lo + count - 1)
    row = np.repeat(np.arange(len(piece)), count)
    offset = np.arange(len(row)) - np.repeat(np.cumsum(count) - count, count)
    z0, dz = _span_depth(setup, spans)
    top = (1 << cfg.depth_bits) - 1
    z = z0.take(row) + dz.take(row) * offset
    depth = np.clip(np.floor(z * top + 0.5), 0, top).astype(np.int64)
    return spans, Fragments(row, piece.take(row), lo.take(row) + offset, py.take(row), depth)


def depth_slopes(setup: Setup):
    """Each piece's window z per doubled sub-pixel unit along x and along y."""
    area = setup.area.astype(np.float64)
    return np.einsum("sk,sk->s", setup.z, setup.edge_a) / area, np.einsum("sk,sk->s", setup.z, setup.edge_b) / area


def _span_depth(setup: Setup, spans: Spans):
    """Window z at each span's first pixel centre and its step per pixel along x."""
    s, h, p = setup, setup.half, spans.piece
    dzdx, dzdy = (slope.take(p) for slope in depth_slopes(setup))
    xc = (2 * spans.x0 + 1) * h - s.x[:, 0].take(p)
    yc = (2 * spans.y + 1) * h - s.y[:, 0].take(p)
    return s.z[:, 0].take(p) + dzdx * xc + dzdy * yc, dzdx * (2 * h)


def _early_depth(frags: Fragments, zbuf, width) -> Fragments:
    """Keep the fragments nearer than every earlier one at their pixel; update ``zbuf``."""
    pix = frags.y * width + frags.x
    shared = _shared_pixels(pix)
    if not shared.any():
        # Every pixel is hit once in this batch: each fragment meets only the buffer.
        ok = frags.depth < zbuf.take(pix)
        zbuf[pix[ok]] = frags.depth[ok]
        return frags if ok.all() else _select(frags, np.flatnonzero(ok))
    single = np.flatnonzero(~shared)
    passed = single[frags.depth[single] < zbuf[pix[single]]]
    zbuf[pix[passed]] = frags.depth[passed]
    multi = np.flatnonzero(shared)
    order = multi[np.argsort(pix[multi], kind="stable")]
    p, d = pix[order], frags.depth[order]
    start = np.ones(len(p), bool)
    start[1:] = p[1:] != p[:-1]
    segment = np.cumsum(start) - 1
    # Offsetting each pixel's run below all earlier runs lets one running minimum restart per pixel.
    shifted = d - (segment << 33)
    running = np.minimum.accumulate(shifted)
    before = np.empty_like(running)
    before[0] = np.iinfo(np.int64).max
    before[1:] = running[:-1]
    ok = (shifted < before) & (d < zbuf[p])
    ends = np.flatnonzero(np.append(start[1:], True))
    zbuf[p[ends]] = np.minimum(zbuf[p[ends]], running[ends] + (segment[ends] << 33))
    return _select(frags, np.sort(np.concatenate([passed, order[ok]])))


def _shared_pixels(pix):
    """(N,) whether another fragment of the batch lies on the same pixel."""
    if not len(pix):
        return np.zeros(0, bool)
    low, high = int(pix.min()), int(pix.max())
    if high - low < 8 * len(pix):
        # A count over the batch's pixel range, not the frame's: batches are small next to 8192² frames.
        return np.bincount(pix - low, minlength=high - low + 1).take(pix - low) > 1
    order = np.argsort(pix, kind="stable")
    p = pix[order]
    same = p[1:] == p[:-1]
    shared = np.zeros(len(pix), bool)
    shared[order[1:][same]] = True
    shared[order[:-1][same]] = True
    return shared


def _select(frags: Fragments, keep) -> Fragments:
    return Fragments(*(getattr(frags, f).take(keep) for f in ("row", "piece", "x", "y", "depth")))
