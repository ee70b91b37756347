"""A fixed frame shaded only where it shows, in bounded memory.

The hardware receives every fragment that passes the early depth test (the
stream of ``render.py``); the frame buffer keeps the last of them at each
pixel. :func:`render_visible` rasterizes the triangles batch by batch against
the whole frame's depth buffer, remembering only each pixel's last writer
(its piece), then builds the stream's records for those fragments alone and
shades them, part by part. Every record is made from the
fragment's own piece, pixel and span, and the triangle records for the
stream's triangles as a whole, so each shaded fragment's colour, and the
image, are those of the full stream bit for bit (``tests/test_visible.py``).

Both passes use the pool's threads (``workers.py``): the rasterizer one band
of rows per thread (a pixel's early test sees that pixel's fragments alone;
the compiled kernel of ``compiled_raster.py`` where there is one, else NumPy's
batches), the shading two tasks a part: its fragment records, and then its
stage. The pool makes the first parts' records while this thread makes the
triangle records, which only the stages need, and each later part's records
as an earlier part's stage is asked for. This thread makes the float bump states
of every triangle a piece comes from while the pool rasterizes (a
triangle's record is its own; the drawn triangles' are picked out after).
With ``skip`` the stage is the compiled one (``model/spec/compiled_stage.py``).

Peak memory is the depth buffer, the last-writer buffer and the image (4 + 4
+ 6 bytes a pixel), the records of a few parts a thread, and each span's
piece, row and first and last column (32 bytes a span): the shading walks
the spans' pixels again and keeps those whose last writer is the span's
piece, so nothing is kept per fragment between the two passes.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from gbump.model.pipeline import workers
from gbump.model.pipeline.color_dda import dda_max_steps, dda_setup
from gbump.model.pipeline.compiled_raster import raster_band, raster_pieces
from gbump.model.pipeline.compiled_spans import pieces, shown_spans
from gbump.model.pipeline.interpolate import span_edges
from gbump.model.pipeline.raster import Fragments, Spans, depth_buffer, raster_batches, row_bands
from gbump.model.pipeline.render import (RenderResult, add_time, build_frame, frame_part, put_rows, render_frame,
                                         scan_frame, sum_stage_stats)
from gbump.model.pipeline.stream import fixed_fragments, fixed_triangles, float_triangles, fragment_parts
from gbump.model.skip.frame import cull_frame_lights, frame_skip_report, object_cones
from gbump.model.spec.compiled_stage import fragment_stage_compiled, kernel_available
from gbump.model.spec.fixedpoint import unorm_code
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.records import FragmentStream, fragment_dtype

__all__ = ["render_visible"]

# Candidate pixels shaded at once: each thread's working set (a few hundred bytes a
# fragment, a few MB a part) is reused from part to part instead of being fresh memory,
# whose first touch costs a page fault a page (a process's first frame showed a third fewer
# faults than with parts four times larger), and the parts share the pool's threads evenly.
_SHADE_PIXELS = 1 << 16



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
    # While the pool rasterizes, this thread makes the colour DDA's set-up, the float bump
    # states of every triangle a piece comes from (each triangle's record is its own: those of
    # the triangles drawn are picked out once the raster knows them) and the bump maps' cones
    # that the light culling weighs.
    candidates = np.flatnonzero(np.bincount(scan.setup.source, minlength=len(prepared.geometry.triangles)))

    def meanwhile():
        # With a pool, its threads make the later half of the bump states once a band is done.
        cut = len(candidates) // 2 if workers.jobs() > 1 and len(candidates) > 1 else len(candidates)
        later = None
        if cut < len(candidates):
            later = workers.pool().submit(float_triangles, prepared, scan.view, candidates[cut:])
        dda = dda_setup(cfg, scan.setup, scan.corner_colors)
        states = float_triangles(prepared, scan.view, candidates[:cut])
        cones = object_cones(prepared, candidates) if skip else None
        if later is not None:
            states = np.concatenate([states, later.result()])
        return dda, states, cones

    zbuf, owner, per_source, steps, batches, (dda, float_candidates, cones) = _last_writers(scan, progress, meanwhile)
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
    background = unorm_code(prepared.scene.background, cfg.color_max).astype(np.uint16)
    width, height = size
    image = np.empty((width * height, 3), np.uint16)
    image[:] = background
    stage = fragment_stage_compiled if skip else fragment_stage_fixed
    per_piece = pieces(scan) if skip else None   # what the span kernel reads of each piece, once

    def record(batch):
        return _records(scan, rank, dda, owner, zbuf, batch, per_piece)

    def shade(part, stream):
        return _stage(stage, image, stream, part, keep)

    def triangle_records():
        tri, tables, palette = fixed_triangles(prepared, float_candidates[np.searchsorted(candidates, used)], used)
        reference = FragmentStream(cfg, tri, np.zeros(0, fragment_dtype(cfg)), tables, palette)
        return (reference, *(cull_frame_lights(scan, reference, used, cones) if skip else (reference, None)))

    if len(batches) > 1 and workers.jobs() > 1:
        parts, made, (reference, stream, cull) = _shade_parallel(batches, record, triangle_records, shade)
    else:
        made = time.perf_counter()
        reference, stream, cull = triangle_records()
        made = time.perf_counter() - made
        parts = [shade(record(batch), stream) for batch in batches]
    _share(timings, time.perf_counter() - start, made, parts)
    del batches, owner, zbuf
    counts = (per_source[used], np.zeros(len(used), np.int64))
    per_triangle = np.zeros(len(used), np.int64)
    for low, part_counts in (p[2] for p in parts):
        per_triangle[low:low + len(part_counts)] += part_counts
    shaded = (per_triangle, counts[1])
    stats["shaded"] = int(shaded[0].sum())
    colors = np.concatenate([np.zeros((0, 3), np.uint16)] + [p[0] for p in parts])
    pix = np.concatenate([np.zeros(0, np.int64)] + [p[1] for p in parts])
    if keep and len(parts) > 1:
        # The bands' parts follow one another band by band; the stream runs piece by
        # piece, each piece's pixels row by row: (piece, pixel) orders the fragments.
        order = np.argsort(np.concatenate([np.zeros(0, np.int64)] + [p[4] for p in parts]) * (width * height) + pix)
        colors, pix = colors[order], pix[order]
    del parts
    start = time.perf_counter()
    image = image.reshape(height, width, 3)
    add_time(timings, "compose", start)
    timings["frame"] = sum(timings.values())
    scan.stats = stats
    stats["skip"] = frame_skip_report(scan, reference, stream if skip else None, cull, counts, shaded)
    if skip:
        stats["skip"]["model_stage"] = "compiled" if kernel_available() else "numpy"
    y = pix // width
    xy = ((pix - y * width).astype(np.uint16), y.astype(np.uint16))   # sides are at most 16384
    return RenderResult("fixed", scan.size, image, None, None, colors, background, cfg.color_max, stats, timings, xy)


def _last_writers(scan, progress, meanwhile, kernel_raster=True):
    """One pass over the batches: depth buffer, last writer (piece, -1 for none) of each pixel,
    stream fragments per input triangle, the colour DDA's longest walk, each batch's
    spans (what the shown fragments are made from), and what ``meanwhile()`` returns,
    called on this thread while the pool rasterizes.

    The frame's rows are cut into one band per thread of the pool (``row_bands``), each
    rasterized on its own: a pixel's early test sees only that pixel's fragments, so
    the bands write disjoint parts of the buffers and their counts add up to the frame's.
    A band is rasterized by the compiled kernel where there is one (``compiled_raster.py``;
    its spans are only those that hold a shown fragment), else, or with ``kernel_raster``
    False (the tests compare the two), by NumPy's batches.
    """
    cfg, setup = scan.cfg, scan.setup
    width, height = scan.size
    zbuf = depth_buffer(cfg, scan.size)
    owner = np.full(width * height, -1, dtype=np.int32)
    bands = row_bands(setup, height, workers.jobs())
    shown = _band_progress(progress, len(bands))

    made = raster_pieces(setup) if kernel_raster else None   # what the kernel reads of each piece, once

    def band(k):
        per_source = np.zeros(len(scan.prepared.geometry.triangles), np.int64)
        compiled = raster_band(scan, zbuf, owner, bands[k], per_source, made) if kernel_raster else None
        if compiled is not None:
            steps, spans = compiled
            report = shown(k)
            if report is not None:
                report(len(setup.source), len(setup.source))
            return per_source, steps, _parts(spans) if len(spans.piece) else []
        steps, batches = 0, []
        for spans, frags in raster_batches(cfg, setup, scan.size, zbuf, shown(k), bands[k]):
            steps = max(steps, dda_max_steps(setup, spans))
            if not len(frags.x):
                continue
            pix = frags.y * width + frags.x
            # The batch's last writer of a pixel is the one fragment that set its depth.
            last = frags.depth == zbuf.take(pix)
            owner[pix[last]] = frags.piece[last]
            per_source += np.bincount(setup.source.take(frags.piece), minlength=len(per_source))
            batches += _parts(spans)
        return per_source, steps, batches

    running = [workers.pool().submit(band, k) for k in range(len(bands))] if len(bands) > 1 else []
    extra = meanwhile()
    done = [job.result() for job in running] if running else [band(0)]
    per_source = sum(d[0] for d in done)
    return zbuf, owner, per_source, max(d[1] for d in done), [b for d in done for b in d[2]], extra


def _band_progress(progress, count):
    """Per band, a ``progress(done, total)`` that reports the bands' pieces together."""
    if progress is None:
        return lambda k: None
    done = [0] * count
    lock = threading.Lock()

    def of(k):
        def report(pieces, total):
            with lock:
                done[k] = pieces
                progress(sum(done), total * count)
        return report
    return of


def _parts(spans):
    """The spans in runs of about :data:`_SHADE_PIXELS` pixels, in order, cut between spans."""
    total = np.cumsum(spans.x1 - spans.x0 + 1)
    cuts = np.searchsorted(total, np.arange(_SHADE_PIXELS, total[-1], _SHADE_PIXELS), side="right")
    bounds = [0, *sorted(set(cuts.tolist()) - {0, len(total)}), len(total)]
    return [Spans(*(getattr(spans, f)[a:b] for f in ("piece", "y", "x0", "x1"))) for a, b in zip(bounds[:-1], bounds[1:])]


# Parts whose fragment records the pool makes ahead of their stage: enough to keep its threads
# busy while this thread makes the triangle records, few enough to bound the memory they hold.
_AHEAD_PER_THREAD = 4


def _shade_parallel(batches, record, triangle_records, stage):
    """``(parts, seconds, triangle_records())``: each batch's ``stage(record(batch), stream)``
    in order, on the pool, with ``stream`` the triangle records' culled stream.

    The pool makes the first parts' fragment records while this thread makes the triangle
    records, which only the stage needs; each later part's records are asked for as an
    earlier part's stage is, so no more than a few parts' records wait at a time."""
    pool = workers.pool()
    ahead = _AHEAD_PER_THREAD * workers.jobs()
    recorded = [pool.submit(record, batch) for batch in batches[:ahead]]
    made = time.perf_counter()
    try:
        records = triangle_records()
    except BaseException:
        for job in recorded:
            job.cancel()
        raise
    made = time.perf_counter() - made
    _, stream, _ = records
    staged = []
    for k in range(len(batches)):
        staged.append(pool.submit(stage, recorded[k].result(), stream))
        recorded[k] = None   # the part's records go with its stage
        if k + ahead < len(batches):
            recorded.append(pool.submit(record, batches[k + ahead]))
    return [job.result() for job in staged], made, records


def _records(scan, rank, dda, owner, zbuf, batch, per_piece):
    """The fragment records of one batch's visible fragments: (fragments, pixels, pieces, the
    first of the part's stream triangles, each fragment's triangle from there, seconds).
    With ``per_piece``, the span kernel's :func:`~gbump.model.pipeline.compiled_spans.pieces`,
    the shown fragments and their attributes come from the kernel (``compiled_spans.py``)."""
    start = time.perf_counter()
    width = scan.size[0]
    spans = batch
    shown = shown_spans(scan, spans, owner, dda, per_piece) if per_piece is not None else None
    edges = None   # the kernel makes the spans' edges itself
    if shown is None:
        edges = span_edges(scan.setup, spans)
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
        uv = gouraud = None
    else:
        row, x, pix, uv, gouraud = shown
        piece, y = spans.piece.take(row), spans.y.take(row)
    frags = Fragments(row, piece, pix - y * width, y, zbuf.take(pix).astype(np.int64))
    frame = frame_part(scan, spans, frags, uv=uv, edges=edges)
    normals, indices, texels = fragment_parts(frame, "fixed")
    triangle = rank.take(frame.source)
    low = int(triangle[0]) if len(triangle) else 0
    frag = fixed_fragments(frame, triangle - low, normals, indices, texels, dda, gouraud)
    return frag, pix, piece, low, triangle - low, time.perf_counter() - start


def _stage(stage, image, stream, recorded, kept):
    """Colours, pixels and pieces (``kept``; else empty), shaded fragments per stream triangle
    (the first of the part's triangles and the counts from there on) and (records, stage)
    seconds of one batch's visible fragments (:func:`_records`), whose colours are written
    into ``image``."""
    frag, pix, piece, low, triangle, made = recorded
    start = time.perf_counter()
    high = low + (int(triangle[-1]) + 1 if len(triangle) else 0)
    part = FragmentStream(stream.cfg, stream.triangles[low:high], frag, stream.power_tables, stream.palette)
    colors = stage(part)
    put_rows(image, pix, colors)
    # Only the part's own run of triangles: a frame has thousands of parts.
    shaded = (low, np.bincount(triangle, minlength=high - low))
    if not kept:
        # New empty arrays: a slice would keep the part's colours and pixels alive (14 bytes a fragment).
        colors, pix, piece = np.zeros((0, 3), colors.dtype), np.zeros(0, pix.dtype), np.zeros(0, piece.dtype)
    return colors, pix, shaded, (made, time.perf_counter() - start), piece


def _share(timings, seconds, serial, parts):
    """Split the shading's wall time between ``stream`` (the triangle records, ``serial``
    seconds, and the parts' fragment records) and ``fragment`` (the stage) as they spent
    it: they overlap on the pool's threads."""
    made = serial + sum(p[3][0] for p in parts)
    staged = sum(p[3][1] for p in parts)
    total = made + staged or 1.0
    timings["stream"] = timings.get("stream", 0.0) + seconds * made / total
    timings["fragment"] = seconds * staged / total
