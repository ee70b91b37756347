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
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from gbump.model.scene.camera import View, make_view
from gbump.model.pipeline.color_dda import dda_colors, dda_max_steps, dda_setup
from gbump.model.config import EngineConfig
from gbump.model.spec.fixedpoint import signed_code, unorm_code
from gbump.model.spec.fast_stage import fragment_stage_fast
from gbump.model.spec.fragment import fragment_stage_fixed, fragment_stage_float
from gbump.model.skip.frame import cull_frame_lights, frame_skip_report
from gbump.model.pipeline.geometry import float_bump_states, vertex_colors
from gbump.model.pipeline.interpolate import linear_attribute, perspective_attribute, span_edges
from gbump.model.pipeline.prepare import PreparedScene, prepare_scene
from gbump.model.spec.quantize import bary_code, quantize_triangles
from gbump.model.pipeline.raster import Fragments, Setup, Spans, rasterize, setup_triangles
from gbump.model.spec.records import FloatFragmentStream, FragmentStream, float_fragment_dtype, fragment_dtype, interpolates
from gbump.model.scene.description import Scene

__all__ = ["MODES", "Frame", "RenderResult", "render_scene", "build_frame", "render_frame", "compose"]

MODES = ("fixed", "float", "ideal")

_PARALLEL_FRAGMENTS = 1 << 17
_POOL = ThreadPoolExecutor(max_workers=2)


@dataclass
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
    edges: tuple = ()

    @property
    def cfg(self) -> EngineConfig:
        return self.prepared.cfg

    def weights(self) -> np.ndarray:
        """Perspective-correct barycentrics (N, 3) of each fragment over its input triangle."""
        return perspective_attribute(self.setup, self.spans, self.fragments, self.setup.weights, self.edges)

    def gouraud(self) -> np.ndarray:
        """The exact screen-linear Gouraud colour (N, 3) (the float rendering's)."""
        return linear_attribute(self.setup, self.spans, self.fragments, self.corner_colors, self.edges)


@dataclass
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
    image[written] = colors[last[written]]
    return image.reshape(height, width, 3)


def _tick(timings, name, start):
    now = time.perf_counter()
    timings[name] = timings.get(name, 0.0) + now - start
    return now


def build_frame(scene_or_prepared, cfg: EngineConfig | None = None, size=(640, 480), progress=None) -> Frame:
    """Geometry, rasterization and depth test of one scene at ``size`` (w, h)."""
    timings = {}
    start = time.perf_counter()
    if isinstance(scene_or_prepared, Scene):
        prepared = prepare_scene(scene_or_prepared, cfg or EngineConfig())
        start = _tick(timings, "assets", start)
    else:
        prepared = scene_or_prepared
        if cfg is not None and cfg != prepared.cfg:
            raise ValueError("the scene was prepared for another configuration; prepare it again")
    cfg, geo, scene = prepared.cfg, prepared.geometry, prepared.scene
    view = make_view(scene.camera, *size)
    colors = vertex_colors(geo, view, scene)
    clip = view.to_clip(geo.positions)
    zero_area = prepared.frames[3]
    candidates = np.flatnonzero(~zero_area)
    cull = np.array([obj.cull for obj in geo.objects], bool)[geo.triangle_object[candidates]]
    start = _tick(timings, "geometry", start)
    stats = {"triangles": len(geo.triangles), "zero_area": int(np.count_nonzero(zero_area))}
    setup = setup_triangles(cfg, clip, geo.triangles[candidates], cull, size, stats)
    setup.source = candidates[setup.source]
    spans, frags = rasterize(cfg, setup, size, progress)
    edges = span_edges(setup, spans)
    source = setup.source.take(frags.piece)
    corner_uv = np.einsum("ski,sic->skc", setup.weights, geo.uvs[geo.triangles[setup.source]])
    uv = perspective_attribute(setup, spans, frags, corner_uv, edges)
    corner_colors = np.einsum("ski,sic->skc", setup.weights, colors[geo.triangles[setup.source]])
    first = _run_starts(source)
    stats.update({
        "drawn": int(len(first)),
        "degenerate_uv": int(np.count_nonzero(prepared.frames[4][source[first]])),
        "fragments": int(len(source)),
        "dda_max_steps": dda_max_steps(setup, spans),
    })
    _tick(timings, "raster", start)
    return Frame(prepared, view, tuple(size), setup, spans, frags, source, uv, corner_colors, stats, timings, edges)


def _run_starts(sorted_values) -> np.ndarray:
    """Indices where a run of equal values starts in a non-decreasing array."""
    if not len(sorted_values):
        return np.zeros(0, np.int64)
    return np.flatnonzero(np.concatenate([[True], sorted_values[1:] != sorted_values[:-1]]))


def render_scene(scene, cfg: EngineConfig | None = None, mode: str = "fixed", size=(640, 480),
                 progress=None, skip: bool = False) -> RenderResult:
    """Render ``scene`` (a Scene or PreparedScene) in ``mode`` at ``size`` = (w, h)."""
    return render_frame(build_frame(scene, cfg, size, progress), mode, skip)


def render_frame(frame: Frame, mode: str = "fixed", skip: bool = False) -> RenderResult:
    """``skip`` (fixed mode): disable the bump lights each triangle cannot use and
    compute the fragment stage's shortcuts (``model/skip/frame.py``,
    ``model/spec/fast_stage.py``); the image is the same bit for bit, and
    ``stats["skip"]`` says what was skipped."""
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
        start = _tick(timings, "fragment", start)
    else:
        triangle_index, float_tri, normals, indices, texels = _stream_parts(frame, mode)
        start = _tick(timings, "stream", start)
        if mode == "fixed":
            stream = reference = _fixed_stream(frame, triangle_index, float_tri, normals, indices, texels)
            cull = None
            if skip:
                stream, cull = cull_frame_lights(frame, stream)
            start = _tick(timings, "stream", start)
            colors, stats["stage"] = _fixed_colors(stream, fragment_stage_fast if skip else fragment_stage_fixed)
            background = unorm_code(frame.prepared.scene.background, cfg.color_max).astype(np.uint16)
        else:
            float_stream = _float_stream(frame, triangle_index, float_tri, normals, indices, texels)
            start = _tick(timings, "stream", start)
            colors = fragment_stage_float(float_stream)
            background = np.asarray(frame.prepared.scene.background, dtype=np.float64)
        start = _tick(timings, "fragment", start)
    xy = (frame.fragments.x, frame.fragments.y)
    image = compose(frame.size, *xy, colors, background)
    _tick(timings, "compose", start)
    timings["frame"] = sum(v for k, v in timings.items() if k != "assets")
    if mode == "fixed":
        # Bookkeeping, outside the frame's time.
        stats["skip"] = frame_skip_report(frame, reference, stream if skip else None, cull)
    return RenderResult(mode, frame.size, image, stream, float_stream, colors, background, cfg.color_max,
                        stats, timings, xy)


def _fixed_colors(stream: FragmentStream, stage=fragment_stage_fixed):
    """``stage`` (the fixed fragment stage) on the stream, in two halves on two threads for large frames.

    NumPy releases the GIL inside its array loops, so the halves overlap on a
    two-core machine; the colours are those of one call, and so are the event
    counts, which are summed.
    """
    n = len(stream.fragments)
    if n < _PARALLEL_FRAGMENTS:
        stats = {}
        return stage(stream, stats), stats
    halves = [FragmentStream(stream.cfg, stream.triangles, stream.fragments[a:b], stream.power_tables, stream.palette)
              for a, b in ((0, n // 2), (n // 2, n))]
    parts = [{}, {}]
    colors = list(_POOL.map(stage, halves, parts))
    stats = {}
    for part in parts:
        for key, value in part.items():
            if isinstance(value, list):
                stats[key] = [a + b for a, b in zip(stats.get(key, [0] * len(value)), value)]
            else:
                stats[key] = stats.get(key, 0) + value
    return np.concatenate(colors), stats


def _stream_parts(frame: Frame, mode: str):
    """What both engine modes share: triangle numbering, float bump states, normals, texels.

    Float normals are made only where they are used: the float mode, the
    direct mode (whose codes quantize them) and the skip test.
    """
    prepared, cfg = frame.prepared, frame.cfg
    geo = prepared.geometry
    first = _run_starts(frame.source)
    used = frame.source[first]
    triangle_index = np.repeat(np.arange(len(first)), np.diff(np.append(first, len(frame.source))))
    float_tri = float_bump_states(cfg, geo, frame.view, prepared.scene, prepared.frames, used, prepared.tangents)
    n = len(frame.source)
    palette_mode = prepared.palettes is not None
    want_normals = mode == "float" or not palette_mode or cfg.skip_unperturbed
    normals = np.empty((n, 3)) if want_normals else None
    indices = np.zeros(n, dtype=np.int64) if palette_mode else None
    texels = None
    obj_of = geo.triangle_object.take(frame.source)
    single = len(geo.objects) == 1
    for k, bump in enumerate(prepared.bump_maps):
        sel = slice(None) if single else np.flatnonzero(obj_of == k)
        uv = frame.uv[sel]
        if palette_mode:
            indices[sel] = prepared.palette_indices[k].take(bump.nearest_index(uv))
            if want_normals:
                normals[sel] = prepared.palettes[prepared.palette_of[k]].normals[indices[sel]]
        else:
            normals[sel] = bump.sample(uv)
        texture = prepared.textures[k]
        if texture is not None:
            if texels is None:
                texels = np.ones((n, 3))
            texels[sel] = texture.sample(uv)
    if cfg.skip_unperturbed:
        # The hardware recognises the unperturbed normal by its code; give the float
        # rendering exactly (0, 0, 1) wherever the code is that one, so both skip alike.
        codes = signed_code(normals, cfg.normal_bits)
        flat = (codes[:, 0] == 0) & (codes[:, 1] == 0) & (codes[:, 2] == cfg.normal_one - 1)
        normals[flat] = (0.0, 0.0, 1.0)
    return triangle_index, float_tri, normals, indices, texels


def _fixed_stream(frame, triangle_index, float_tri, normals, indices, texels) -> FragmentStream:
    cfg, prepared = frame.cfg, frame.prepared
    tri, tables = quantize_triangles(cfg, float_tri)
    frag = np.zeros(len(triangle_index), dtype=fragment_dtype(cfg))
    frag["triangle"] = triangle_index
    frag["x"], frag["y"] = frame.fragments.x, frame.fragments.y
    dda = dda_setup(cfg, frame.setup, frame.corner_colors)
    frag["gouraud"] = dda_colors(cfg, frame.setup, frame.spans, frame.fragments, dda)
    frag["texel"] = cfg.color_max if texels is None else unorm_code(texels, cfg.color_max)
    if interpolates(cfg):
        frag["bary"] = bary_code(frame.weights(), cfg.interp_frac_bits)
    palette = None
    if indices is not None:
        frag["index"] = indices
        palette = np.stack([p.codes for p in prepared.palettes])
        if len(palette) == 1:
            palette = palette[0]
        else:
            objects = prepared.geometry.triangle_object[frame.source[_run_starts(frame.source)]]
            tri["palette"] = np.asarray(prepared.palette_of)[objects]
    else:
        frag["normal"] = signed_code(normals, cfg.normal_bits)
    return FragmentStream(cfg, tri, frag, tables, palette)


def _float_stream(frame, triangle_index, float_tri, normals, indices, texels) -> FloatFragmentStream:
    cfg = frame.cfg
    frag = np.zeros(len(triangle_index), dtype=float_fragment_dtype(cfg))
    frag["triangle"] = triangle_index
    frag["x"], frag["y"] = frame.fragments.x, frame.fragments.y
    frag["gouraud"] = frame.gouraud()
    frag["texel"] = 1.0 if texels is None else texels
    frag["normal"] = normals
    if interpolates(cfg):
        frag["bary"] = frame.weights()
    return FloatFragmentStream(cfg, float_tri, frag)
