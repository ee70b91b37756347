"""Whole frames: geometry stage → rasterizer → fragment stream → fragment stage → frame buffer.

``render_scene(scene, cfg, mode, size)`` gives a :class:`RenderResult`. For the
``fixed`` mode it holds the exact :class:`FragmentStream` the RTL receives and
the pixel of every fragment, so that replacing the model's colours by the
RTL's and calling :meth:`RenderResult.recompose` rebuilds the image.

The three modes share geometry, coverage and the early depth test; they
differ only in what reaches the pixels:

- ``fixed``: codes everywhere (bump states quantized, Gouraud colour from the
  colour DDA, palette indices or normal codes), ``fragment_stage_fixed``;
- ``float``: the same algorithm in float64 (screen-linear Gouraud colour,
  float normals, exact powers), ``fragment_stage_float``;
- ``ideal``: per-pixel Phong with Blinn bump mapping (``model/pipeline/ideal.py``).
"""

from __future__ import annotations

import time
from dataclasses import field

import numpy as np

from gbump.model.values import holder
from gbump.model.metrics import coverage_mask
from gbump.model.scene.camera import View, make_view
from gbump.model.pipeline import workers
from gbump.model.pipeline.color_dda import dda_max_steps
from gbump.model.config import EngineConfig
from gbump.model.spec.fixedpoint import unorm_code
from gbump.model.spec.fast_stage import fragment_stage_fast
from gbump.model.spec.fragment import fragment_stage_fixed, fragment_stage_float
from gbump.model.skip.frame import cull_frame_lights, frame_skip_report
from gbump.model.pipeline.geometry import vertex_colors
from gbump.model.pipeline.interpolate import linear_attribute, perspective_attribute, span_edges
from gbump.model.pipeline.prepare import PreparedScene, prepare_scene
from gbump.model.pipeline.raster import Fragments, Setup, Spans, join_setups, rasterize, setup_triangles
from gbump.model.pipeline.stream import (drawn_sources, fixed_fragments, fixed_triangles, float_fragments,
                                         float_triangles, fragment_parts, run_starts, triangle_numbers)
from gbump.model.spec.records import FloatFragmentStream, FragmentStream
from gbump.model.scene.description import Scene

__all__ = ["MODES", "Frame", "Scan", "RenderResult", "render_scene", "scan_frame", "frame_part", "build_frame",
           "render_frame", "compose", "add_time", "fixed_colors", "sum_stage_stats", "put_rows"]

MODES = ("fixed", "float", "ideal")

_PARALLEL_FRAGMENTS = 1 << 17
_PARALLEL_TRIANGLES = 1 << 13   # a run of triangles worth setting up on a thread of its own


@holder
class Frame:
    """One scene at one size after geometry, rasterization and the depth test.

    ``fragments`` are the survivors of the early depth test in stream order,
    ``spans`` the spans they lie on; ``source`` (N,) is each fragment's input
    triangle and ``uv`` (N, 2) its perspective-correct texture coordinate.
    """

    prepared: PreparedScene
    view: View
    size: tuple
    setup: Setup
    spans: Spans
    fragments: Fragments
    source: np.ndarray
    uv: np.ndarray
    corner_colors: np.ndarray  # (S, 3, 3) Gouraud colour of each piece corner
    stats: dict
    timings: dict
    edges: tuple | None = None   # the spans' edges (interpolate.span_edges), None until needed

    @property
    def cfg(self) -> EngineConfig:
        return self.prepared.cfg

    def span_edges(self) -> tuple:
        """The spans' edges (``interpolate.span_edges``), made on first use."""
        if self.edges is None:
            self.edges = span_edges(self.setup, self.spans)
        return self.edges

    def weights(self) -> np.ndarray:
        """Perspective-correct barycentrics (N, 3) of each fragment over its input triangle."""
        return perspective_attribute(self.setup, self.spans, self.fragments, self.setup.weights, self.span_edges())

    def gouraud(self) -> np.ndarray:
        """The exact screen-linear Gouraud colour (N, 3) (the float rendering's)."""
        return linear_attribute(self.setup, self.spans, self.fragments, self.corner_colors, self.span_edges())


@holder
class RenderResult:
    """One rendered frame.

    Attributes
    ----------
    mode : str
    size : (width, height)
    image : (height, width, 3) uint16 codes (``fixed``) or float64 in [0, 1]
    stream : FragmentStream or None
        The fixed mode's stream: what the RTL receives.
    float_stream : FloatFragmentStream or None
        The float mode's stream.
    colors : (N, 3)
        The colour of every fragment, in stream order and in the image's type.
    background : (3,)
        The colour of pixels no fragment reaches, in the image's type.
    color_max : int
        The code of 1.0 (``fixed``).
    stats, timings : dict
        Counts (triangles, fragments, fragment-stage events) and seconds per stage.
    xy : (x, y)
        The pixel of every fragment, in stream order.
    """

    mode: str
    size: tuple
    image: np.ndarray
    stream: FragmentStream | None
    float_stream: FloatFragmentStream | None
    colors: np.ndarray
    background: np.ndarray
    color_max: int
    stats: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    xy: tuple = ()

    def covered(self) -> np.ndarray:
        """(height, width) booleans: the pixels some fragment reached (the objects, not the background)."""
        return coverage_mask(self.image.shape, self.xy)

    def recompose(self, colors) -> np.ndarray:
        """The image with these per-fragment colours (e.g. the RTL's) in place of the model's."""
        return compose(self.size, *self.xy, colors, self.background)


def compose(size, x, y, colors, background) -> np.ndarray:
    """Frame buffer (h, w, 3): the background, then each fragment's colour, last write wins."""
    width, height = size
    colors = np.asarray(colors)
    image = np.empty((height * width, 3), dtype=colors.dtype)
    image[:] = np.asarray(background, dtype=colors.dtype)
    pix = np.asarray(y, dtype=np.int64) * width + np.asarray(x, dtype=np.int64)
    # The last fragment per pixel; ufunc.at applies every index in order, unlike assignment.
    last = np.full(height * width, -1, dtype=np.int64)
    np.maximum.at(last, pix, np.arange(len(pix)))
    written = np.flatnonzero(last >= 0)
    put_rows(image, written, colors[last[written]])
    return image.reshape(height, width, 3)


def put_rows(image, index, rows) -> None:
    """``image[index] = rows`` for an image of rows (P, C) and no pixel twice in ``index``, each
    row moved as one item of its C elements' bytes: indexing moves them one at a time, about three
    times slower (65,536 rows at random pixels of a 1024² image: 4.9 against 1.7 ms, docs/benchmarks.md)."""
    rows = np.ascontiguousarray(rows, dtype=image.dtype)
    item = np.dtype((np.void, image.dtype.itemsize * image.shape[1]))
    image.view(item)[:, 0][index] = rows.view(item)[:, 0]


def add_time(timings, name, start):
    """Add the seconds since ``start`` to ``timings[name]``; the time now."""
    now = time.perf_counter()
    timings[name] = timings.get(name, 0.0) + now - start
    return now


@holder
class Scan:
    """One scene at one size after geometry and triangle set-up, before any pixel.

    ``corner_colors`` and ``corner_uv`` (S, 3, C) are each piece corner's Gouraud
    colour and texture coordinate; ``stats`` counts the triangles so far.
    """

    prepared: PreparedScene
    view: View
    size: tuple
    setup: Setup
    corner_colors: np.ndarray
    corner_uv: np.ndarray
    stats: dict

    @property
    def cfg(self) -> EngineConfig:
        return self.prepared.cfg


def _prepared(scene_or_prepared, cfg, timings):
    if isinstance(scene_or_prepared, Scene):
        start = time.perf_counter()
        prepared = prepare_scene(scene_or_prepared, cfg or EngineConfig())
        add_time(timings, "assets", start)
        return prepared
    if cfg is not None and cfg != scene_or_prepared.cfg:
        raise ValueError("the scene was prepared for another configuration; prepare it again")
    return scene_or_prepared


def scan_frame(prepared: PreparedScene, size) -> Scan:
    """Geometry stage and triangle set-up of a prepared scene at ``size`` (w, h)."""
    cfg, geo, scene = prepared.cfg, prepared.geometry, prepared.scene
    view = make_view(scene.camera, *size)
    colors = vertex_colors(geo, view, scene)
    clip = view.to_clip(geo.positions)
    zero_area = prepared.frames[3]
    candidates = np.flatnonzero(~zero_area)
    cull = np.array([obj.cull for obj in geo.objects], bool)[geo.triangle_object[candidates]]
    stats = {"triangles": len(geo.triangles), "zero_area": int(np.count_nonzero(zero_area))}

    def part(rows):
        # Each triangle is set up on its own: runs of them can be set up apart, their
        # pieces joined in order, their counts added.
        counts = {}
        piece = setup_triangles(cfg, clip, geo.triangles[candidates[rows]], cull[rows], size, counts)
        piece.source = candidates[rows][piece.source]
        return piece, counts

    count = min(workers.jobs(), max(len(candidates) // _PARALLEL_TRIANGLES, 1))
    runs = np.array_split(np.arange(len(candidates)), count)
    done = list(workers.pool().map(part, runs)) if len(runs) > 1 else [part(runs[0])]
    setup = join_setups([piece for piece, _ in done])
    for _, counts in done:
        for key, value in counts.items():
            stats[key] = stats.get(key, 0) + value
    corners = geo.triangles[setup.source]
    corner_uv = _piece_corners(setup, geo.uvs[corners])
    corner_colors = _piece_corners(setup, colors[corners])
    return Scan(prepared, view, tuple(size), setup, corner_colors, corner_uv, stats)


def _piece_corners(setup: Setup, values):
    """Each piece corner's value (S, 3, C) from its source corners' ``values`` (S, 3, C).

    A piece no plane cut has the identity weights, whose sum of products
    1·v + 0·a + 0·b is v itself (up to the sign of a zero, which no later step
    can tell): only the clipped pieces are weighed.
    """
    out = values.copy()
    cut = np.flatnonzero(setup.clipped)
    if len(cut):
        out[cut] = np.einsum("ski,sic->skc", setup.weights[cut], values[cut])
    return out


def frame_part(scan: Scan, spans: Spans, frags: Fragments, stats=None, timings=None, uv=None, edges=None) -> Frame:
    """The :class:`Frame` of some of a scan's fragments (``frags.row`` indexes ``spans``);
    ``uv`` and ``edges``, if at hand, are their texture coordinates and the spans' edges
    (made here only if the texture coordinates need them)."""
    source = scan.setup.source.take(frags.piece)
    if uv is None:
        edges = span_edges(scan.setup, spans) if edges is None else edges
        uv = perspective_attribute(scan.setup, spans, frags, scan.corner_uv, edges)
    return Frame(scan.prepared, scan.view, scan.size, scan.setup, spans, frags, source, uv, scan.corner_colors,
                 dict(scan.stats) if stats is None else stats, timings or {}, edges)


def build_frame(scene_or_prepared, cfg: EngineConfig | None = None, size=(640, 480), progress=None) -> Frame:
    """Geometry, rasterization and depth test of one scene at ``size`` (w, h)."""
    timings = {}
    prepared = _prepared(scene_or_prepared, cfg, timings)
    start = time.perf_counter()
    scan = scan_frame(prepared, size)
    start = add_time(timings, "geometry", start)
    spans, frags = rasterize(prepared.cfg, scan.setup, size, progress)
    frame = frame_part(scan, spans, frags, timings=timings)
    first = run_starts(frame.source)
    frame.stats.update({
        "drawn": int(len(first)),
        "degenerate_uv": int(np.count_nonzero(prepared.frames[4][frame.source[first]])),
        "fragments": int(len(frame.source)),
        "shaded": int(len(frame.source)),
        "dda_max_steps": dda_max_steps(scan.setup, spans),
    })
    add_time(timings, "raster", start)
    return frame


def render_scene(scene, cfg: EngineConfig | None = None, mode: str = "fixed", size=(640, 480),
                 progress=None, skip: bool = False, stream_ready=None) -> RenderResult:
    """Render ``scene`` (a Scene or PreparedScene) in ``mode`` at ``size`` = (w, h)."""
    return render_frame(build_frame(scene, cfg, size, progress), mode, skip, stream_ready)


def render_frame(frame: Frame, mode: str = "fixed", skip: bool = False, stream_ready=None) -> RenderResult:
    """``skip`` (fixed mode): disable the bump lights each triangle cannot use and
    compute the fragment stage's shortcuts (``model/skip/frame.py``,
    ``model/spec/fast_stage.py``); the image is the same bit for bit, and
    ``stats["skip"]`` says what was skipped.

    ``stream_ready`` (fixed mode), if given, is called with the stream as soon as
    it is made, before the fragment stage runs: co-simulation starts the
    simulator on it there, so that the two overlap."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, not {mode!r}")
    timings = dict(frame.timings)
    start = time.perf_counter()
    cfg = frame.cfg
    stats = dict(frame.stats)
    stream = float_stream = None
    if mode == "ideal":
        from gbump.model.pipeline.ideal import ideal_colors
        colors = ideal_colors(frame)
        background = np.asarray(frame.prepared.scene.background, dtype=np.float64)
        start = add_time(timings, "fragment", start)
    else:
        used = drawn_sources(frame.source)
        triangle_index = triangle_numbers(frame.source)
        float_tri = float_triangles(frame.prepared, frame.view, used)
        normals, indices, texels = fragment_parts(frame, mode)
        start = add_time(timings, "stream", start)
        if mode == "fixed":
            tri, tables, palette = fixed_triangles(frame.prepared, float_tri, used)
            frag = fixed_fragments(frame, triangle_index, normals, indices, texels)
            stream = reference = FragmentStream(cfg, tri, frag, tables, palette)
            cull = None
            if skip:
                stream, cull = cull_frame_lights(frame, stream)
            start = add_time(timings, "stream", start)
            if stream_ready is not None:
                stream_ready(stream)
            colors, stats["stage"] = fixed_colors(stream, fragment_stage_fast if skip else fragment_stage_fixed)
            background = unorm_code(frame.prepared.scene.background, cfg.color_max).astype(np.uint16)
        else:
            frag = float_fragments(frame, triangle_index, normals, texels)
            float_stream = FloatFragmentStream(cfg, float_tri, frag)
            start = add_time(timings, "stream", start)
            colors = fragment_stage_float(float_stream)
            background = np.asarray(frame.prepared.scene.background, dtype=np.float64)
        start = add_time(timings, "fragment", start)
    xy = (frame.fragments.x, frame.fragments.y)
    image = compose(frame.size, *xy, colors, background)
    add_time(timings, "compose", start)
    timings["frame"] = sum(v for k, v in timings.items() if k != "assets")
    if mode == "fixed":
        # Bookkeeping, outside the frame's time.
        stats["skip"] = frame_skip_report(frame, reference, stream if skip else None, cull)
        if skip:
            stats["skip"]["model_stage"] = "numpy"   # the event counts need the NumPy stage
    return RenderResult(mode, frame.size, image, stream, float_stream, colors, background, cfg.color_max,
                        stats, timings, xy)


def fixed_colors(stream: FragmentStream, stage=fragment_stage_fixed):
    """``stage`` (the fixed fragment stage) on the stream, in parts on the pool's threads for large frames.

    NumPy releases the GIL inside its array loops, so the parts overlap on
    several cores; the colours are those of one call, and so are the event
    counts, which are summed.
    """
    n = len(stream.fragments)
    parts = min(workers.jobs(), max(n // _PARALLEL_FRAGMENTS, 1))
    if parts == 1:
        stats = {}
        return stage(stream, stats), stats
    cuts = [n * i // parts for i in range(parts + 1)]
    pieces = [FragmentStream(stream.cfg, stream.triangles, stream.fragments[a:b], stream.power_tables, stream.palette)
              for a, b in zip(cuts[:-1], cuts[1:])]
    counts = [{} for _ in pieces]
    colors = list(workers.pool().map(stage, pieces, counts))
    return np.concatenate(colors), sum_stage_stats(counts)


def sum_stage_stats(parts) -> dict:
    """The fragment stage's event counts of several parts of a stream, summed."""
    stats = {}
    for part in parts:
        for key, value in part.items():
            if isinstance(value, list):
                stats[key] = [a + b for a, b in zip(stats.get(key, [0] * len(value)), value)]
            else:
                stats[key] = stats.get(key, 0) + value
    return stats
