"""A fixed frame shaded only where it shows, in bounded memory.

The hardware receives every fragment that passes the early depth test (the
stream of ``render.py``); the frame buffer keeps the last of them at each
pixel. :func:`render_visible` rasterizes the triangles batch by batch against
the whole frame's depth buffer, remembering only each pixel's last writer
(its piece), then builds the stream's records for those fragments alone and
shades them, part by part (on the pool's threads). Every record is made from the
fragment's own piece, pixel and span, and the triangle records for the
stream's triangles as a whole, so each shaded fragment's colour, and the
image, are those of the full stream bit for bit (``tests/test_visible.py``).

Peak memory is the depth buffer, the last-writer buffer and the image (4 + 4
+ 6 bytes a pixel), one part's working set on each thread, and each span's
piece, row and first and last column (32 bytes a span): the shading walks
the spans' pixels again and keeps those whose last writer is the span's
piece, so nothing is kept per fragment between the two passes.
"""

from __future__ import annotations

import time

import numpy as np

from gbump.model.pipeline import workers
from gbump.model.pipeline.color_dda import dda_max_steps, dda_setup
from gbump.model.pipeline.raster import Fragments, Spans, depth_buffer, raster_batches
from gbump.model.pipeline.render import (RenderResult, add_time, build_frame, frame_part, render_frame, scan_frame,
                                         sum_stage_stats)
from gbump.model.pipeline.stream import fixed_fragments, fixed_triangles, float_triangles, fragment_parts
from gbump.model.skip.frame import cull_frame_lights, frame_skip_report
from gbump.model.spec.fast_stage import fragment_stage_fast
from gbump.model.spec.fixedpoint import unorm_code
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.records import FragmentStream, fragment_dtype

__all__ = ["render_visible"]

# Candidate pixels shaded at once: each thread's working set (a few hundred bytes a
# fragment) stays small, and even a 1024² frame is shared by the pool's threads.
_SHADE_PIXELS = 1 << 18



def render_visible(prepared, size, skip: bool = False, progress=None, keep: bool = True) -> RenderResult:
    """The ``fixed`` image of ``render_frame(build_frame(prepared, size=size), "fixed", skip)``.

    ``stats["fragments"]`` counts the stream's fragments, ``stats["shaded"]``
    those the model shaded; ``colors`` and ``xy`` are the shaded ones', in
    stream order (``keep``; otherwise empty, for the image alone in less
    memory), and ``stream`` is None. With ``skip_unperturbed`` the skip
    report needs every fragment's normal, so the whole stream is made.
    """
    if prepared.cfg.skip_unperturbed:
        return render_frame(build_frame(prepared, size=size, progress=progress), "fixed", skip)
    cfg = prepared.cfg
    timings = {}
    start = time.perf_counter()
    scan = scan_frame(prepared, size)
    start = add_time(timings, "geometry", start)
    zbuf, owner, per_source, steps, batches = _last_writers(scan, progress)
    used = np.flatnonzero(per_source)
    rank = np.cumsum(per_source > 0) - 1
    stats = dict(scan.stats)
    stats.update({
        "drawn": int(len(used)),
        "degenerate_uv": int(np.count_nonzero(prepared.frames[4][used])),
        "fragments": int(per_source.sum()),
        "dda_max_steps": steps,
    })
    start = add_time(timings, "raster", start)
    tri, tables, palette = fixed_triangles(prepared, float_triangles(prepared, scan.view, used), used)
    reference = FragmentStream(cfg, tri, np.zeros(0, fragment_dtype(cfg)), tables, palette)
    stream, cull = cull_frame_lights(scan, reference, used) if skip else (reference, None)
    dda = dda_setup(cfg, scan.setup, scan.corner_colors)
    start = add_time(timings, "stream", start)
    background = unorm_code(prepared.scene.background, cfg.color_max).astype(np.uint16)
    width, height = size
    image = np.empty((width * height, 3), np.uint16)
    image[:] = background
    stage = fragment_stage_fast if skip else fragment_stage_fixed

    def shade(batch):
        return _shade(scan, stream, rank, dda, stage, image, owner, zbuf, batch, keep)

    if len(batches) > 1 and workers.jobs() > 1:
        parts = list(workers.pool().map(shade, batches))
    else:
        parts = [shade(batch) for batch in batches]
    _share(timings, time.perf_counter() - start, parts)
    del batches, owner, zbuf
    counts = (per_source[used], np.zeros(len(used), np.int64))
    shaded = (sum((p[2] for p in parts), np.zeros(len(used), np.int64)), counts[1])
    stats["shaded"] = int(shaded[0].sum())
    colors = np.concatenate([np.zeros((0, 3), np.uint16)] + [p[0] for p in parts])
    pix = np.concatenate([np.zeros(0, np.int64)] + [p[1] for p in parts])
    del parts
    start = time.perf_counter()
    image = image.reshape(height, width, 3)
    add_time(timings, "compose", start)
    timings["frame"] = sum(timings.values())
    scan.stats = stats
    stats["skip"] = frame_skip_report(scan, reference, stream if skip else None, cull, counts, shaded)
    y = pix // width
    xy = ((pix - y * width).astype(np.uint16), y.astype(np.uint16))   # sides are at most 16384
    return RenderResult("fixed", scan.size, image, None, None, colors, background, cfg.color_max, stats, timings, xy)


def _last_writers(scan, progress):
    """One pass over the batches: depth buffer, last writer (piece, -1 for none) of each pixel,
    stream fragments per input triangle, the colour DDA's longest walk, and each batch's
    spans (what the shown fragments are made from)."""
    cfg, setup = scan.cfg, scan.setup
    width, height = scan.size
    zbuf = depth_buffer(cfg, scan.size)
    owner = np.full(width * height, -1, dtype=np.int32)
    per_source = np.zeros(len(scan.prepared.geometry.triangles), np.int64)
    steps, batches = 0, []
    for spans, frags in raster_batches(cfg, setup, scan.size, zbuf, progress):
        steps = max(steps, dda_max_steps(setup, spans))
        if not len(frags.x):
            continue
        pix = frags.y * width + frags.x
        # The batch's last writer of a pixel is the one fragment that set its depth.
        last = frags.depth == zbuf.take(pix)
        owner[pix[last]] = frags.piece[last]
        per_source += np.bincount(setup.source.take(frags.piece), minlength=len(per_source))
        batches += _parts(spans)
    return zbuf, owner, per_source, steps, batches


def _parts(spans):
    """The spans in runs of about :data:`_SHADE_PIXELS` pixels, in order, cut between spans."""
    total = np.cumsum(spans.x1 - spans.x0 + 1)
    cuts = np.searchsorted(total, np.arange(_SHADE_PIXELS, total[-1], _SHADE_PIXELS), side="right")
    bounds = [0, *sorted(set(cuts.tolist()) - {0, len(total)}), len(total)]
    return [Spans(*(getattr(spans, f)[a:b] for f in ("piece", "y", "x0", "x1"))) for a, b in zip(bounds[:-1], bounds[1:])]


def _shade(scan, stream, rank, dda, stage, image, owner, zbuf, batch, kept):
    """Colours and pixels (``kept``; else empty), shaded fragments per stream triangle and
    (stream, fragment) seconds of one batch's visible fragments, whose colours are written into
    ``image``."""
    start = time.perf_counter()
    width = scan.size[0]
    spans = batch
    # Every pixel of the batch's spans, in the rasterizer's order; a piece covers a pixel once,
    # so the one that shows is the one its pixel's last writer names (which passed the early test).
    count = spans.x1 - spans.x0 + 1
    row = np.repeat(np.arange(len(count)), count)
    x = np.arange(len(row)) - np.repeat(np.cumsum(count) - count - spans.x0, count)
    piece, y = spans.piece.take(row), spans.y.take(row)
    pix = y * width + x
    keep = owner.take(pix) == piece
    if not keep.all():
        row, piece, y, pix = row[keep], piece[keep], y[keep], pix[keep]
    frags = Fragments(row, piece, pix - y * width, y, zbuf.take(pix).astype(np.int64))
    frame = frame_part(scan, spans, frags)
    normals, indices, texels = fragment_parts(frame, "fixed")
    triangle = rank.take(frame.source)
    low = int(triangle[0]) if len(triangle) else 0
    high = int(triangle[-1]) + 1 if len(triangle) else 0
    frag = fixed_fragments(frame, triangle - low, normals, indices, texels, dda)
    part = FragmentStream(stream.cfg, stream.triangles[low:high], frag, stream.power_tables, stream.palette)
    made = time.perf_counter()
    colors = stage(part)
    image[pix] = colors
    shaded = np.bincount(triangle, minlength=len(stream.triangles))
    if not kept:
        # New empty arrays: a slice would keep the part's colours and pixels alive (14 bytes a fragment).
        colors, pix = np.zeros((0, 3), colors.dtype), np.zeros(0, pix.dtype)
    return colors, pix, shaded, (made - start, time.perf_counter() - made)


def _share(timings, seconds, parts):
    """Split the shading's wall time between ``stream`` and ``fragment`` as the parts spent it
    (they overlap on the pool's threads)."""
    made = sum(p[3][0] for p in parts)
    staged = sum(p[3][1] for p in parts)
    total = made + staged or 1.0
    timings["stream"] = timings.get("stream", 0.0) + seconds * made / total
    timings["fragment"] = seconds * staged / total
