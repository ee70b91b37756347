"""Lossless skipping in a rendered frame: the bump lights each triangle cannot use.

:func:`cull_frame_lights` wires the cone test of :mod:`gbump.model.skip.cones` into
the geometry stage's bump states. Per object, each tile of its bump map gets
the cone of the normals the fragment stage can see there:

- palette mode: the decoded palette codes of the indices in the tile, exactly
  what the fragments fetch (slack 0);
- direct mode: the map's float normals, with the slack of their quantization
  (``stage_bounds(cfg, 1).normal``). Bilinear filtering blends four
  neighbours and renormalizes: the result stays in the cone of the footprint
  widened by one texel (a cone narrower than a half-space is convex), its
  code within the slack.

A triangle gathers the cones of the tiles its UV footprint covers; triangles
whose every light provably keeps a diffuse term skip the test. With
``skip_unperturbed``, texels whose code is the unperturbed one are left out
(their fragments get no blend whatever the enables say), and a triangle that
can sample nothing else gets every light disabled. Only the paper's constant
L and H are culled: interpolated vectors vary over the triangle.

:func:`frame_skip_report` says what a frame skipped: light slots, the
fragment-light cycles they would have cost, unperturbed fragments and the
triangles dropped before any per-fragment work.
"""

from __future__ import annotations

import weakref

import numpy as np

from gbump.model.values import holder
from gbump.model.pipeline.raster import corner_max, corner_min
from gbump.model.spec.bound_cache import stage_bounds
from gbump.model.spec.fast_stage import fast_path_work, fragments_per_triangle
from gbump.model.spec.fixedpoint import decode_signed, signed_code
from gbump.model.spec.fragment import enabled_slots, unperturbed_mask
from gbump.model.spec.record_fields import interpolates
from gbump.model.spec.records import FragmentStream
from gbump.model.skip.cones import cull_lights, half_intensity_lsb, tile_cones, triangle_cones

__all__ = ["TILE", "cone_tile", "MapCones", "map_cones", "triangle_footprints", "cull_frame_lights", "object_cones",
           "light_cycles", "frame_skip_report"]

TILE = 16  # texels per side of a cone tile, at most

# prepared scene -> {object: MapCones}, dropped with the scene. Kept by the scene rather than by a
# digest of the map: hashing a map's normals and palette took half as long as measuring its cones,
# at every frame, and a process's one frame paid for both.
_CONES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def cone_tile(rows: int, cols: int, limit: int = TILE) -> int:
    """The largest power of two up to ``limit`` dividing both sides of a map.

    Tiles must not straddle the map's wrap: a footprint that runs past the
    last column continues in the first tile.
    """
    tile = 1
    while tile * 2 <= limit and rows % (tile * 2) == 0 and cols % (tile * 2) == 0:
        tile *= 2
    return tile


@holder
class MapCones:
    """The tile cones of one object's bump map: ``cos`` and ``length`` (tiles_v, tiles_u),
    the ``tile`` side, the map's ``size`` (cols, rows) and ``repeat`` (u, v)."""

    cos: np.ndarray
    length: np.ndarray
    tile: int
    size: tuple
    repeat: tuple


def map_cones(prepared, k: int) -> MapCones:
    """The cones of object ``k``'s bump map, as the fragment stage sees its normals;
    each is measured once per prepared scene."""
    made = _CONES.setdefault(prepared, {})
    if k not in made:
        made[k] = _map_cones(prepared, k)
    return made[k]


def _map_cones(prepared, k: int) -> MapCones:
    cfg = prepared.cfg
    bump = prepared.bump_maps[k]
    rows, cols = bump.values.shape[:2]
    codes = None
    if prepared.palettes is not None:
        palette = prepared.palettes[prepared.palette_of[k]]
        codes = palette.codes[prepared.palette_indices[k]]
        normals = decode_signed(codes, cfg.normal_bits).reshape(rows, cols, 3)
    else:
        normals = bump.values
        if bump.filter == "nearest":
            # A nearest fetch hands the texel itself to the quantizer.
            codes = signed_code(normals.reshape(-1, 3), cfg.normal_bits)
    ignore = None
    if cfg.skip_unperturbed and codes is not None:
        ignore = unperturbed_mask(cfg, codes).reshape(rows, cols)
    tile = cone_tile(rows, cols)
    cos, length = tile_cones(normals, tile, ignore)
    return MapCones(cos, length, tile, (cols, rows), tuple(bump.repeat))


def triangle_footprints(prepared, triangles, cones: MapCones):
    """Texel bounds (T, 2) (u, v), unwrapped, of the input ``triangles``' UVs on a map."""
    geo = prepared.geometry
    scale = np.asarray(cones.repeat, dtype=np.float64) * np.asarray(cones.size, dtype=np.float64)
    corners = [geo.uvs.take(geo.triangles[triangles, j], axis=0) * scale for j in range(3)]
    return (np.minimum(np.minimum(corners[0], corners[1]), corners[2]),
            np.maximum(np.maximum(corners[0], corners[1]), corners[2]))


def _distinct(sorted_values):
    """The distinct values of a non-decreasing array (its runs), without a sort or a hash."""
    if not len(sorted_values):
        return sorted_values
    return sorted_values[np.concatenate([[True], sorted_values[1:] != sorted_values[:-1]])]


def _stream_sources(frame):
    """The input triangle of each of the stream's triangles (runs of ``frame.source``)."""
    return _distinct(frame.source)


def object_cones(prepared, triangles):
    """The bump-map cones :func:`cull_frame_lights` weighs for the input ``triangles``, by
    object (in order), or None where it culls nothing. They depend on the scene alone, so
    a frame can make them while it rasterizes."""
    if interpolates(prepared.cfg):
        return None
    objects = prepared.geometry.triangle_object[triangles]
    return {int(k): map_cones(prepared, int(k)) for k in np.flatnonzero(np.bincount(objects))}


def cull_frame_lights(frame, stream: FragmentStream, used=None, cones=None):
    """``stream`` with every light slot disabled that adds exactly nothing to its triangle.

    Returns ``(stream, report)``; ``report`` counts ``light_slots_disabled``,
    ``triangles_touched`` and ``triangles_dark`` (every light now off), or says
    why nothing was culled. ``used`` is the input triangle of each of the
    stream's triangles (default: the runs of ``frame.source``); ``cones``,
    :func:`object_cones` of those or more triangles, if made already.
    """
    cfg, prepared = frame.cfg, frame.prepared
    if interpolates(cfg):
        return stream, {"applied": False, "reason": "interpolated light or half vectors vary over a triangle"}
    if used is None:
        used = _stream_sources(frame)
    objects = prepared.geometry.triangle_object[used]
    cones = object_cones(prepared, used) if cones is None else cones
    maps = {int(k): cones[int(k)] for k in np.flatnonzero(np.bincount(objects))}   # the objects, in order
    test = np.flatnonzero(_candidates(cfg, stream.triangles, objects, maps))
    cos = np.ones(len(test))
    length = np.zeros(len(test))
    for k, cones in maps.items():
        sel = np.flatnonzero(objects[test] == k)
        lo, hi = triangle_footprints(prepared, used[test[sel]], cones)
        cos[sel], length[sel] = triangle_cones(cones.cos, cones.length, lo, hi, cones.size, cones.tile)
    slack = 0.0 if cfg.normal_source == "palette" else stage_bounds(cfg, 1.0).normal
    tested, _ = cull_lights(cfg, stream.triangles[test], stream.power_tables, cos, length, slack)
    # Nothing but skipped (unperturbed) texels under the footprint: no fragment of it blends.
    blank = np.zeros(len(used), bool)
    blank[test] = cfg.skip_unperturbed & (length == 0) & (cos >= 1.0)
    before = stream.triangles["enable"]
    tri = stream.triangles.copy()
    tri["enable"][test] = tested["enable"]
    tri["enable"][blank] = 0
    disabled = np.bitwise_count(before) - np.bitwise_count(tri["enable"])
    culled = FragmentStream(cfg, tri, stream.fragments, stream.power_tables, stream.palette)
    return culled, {
        "applied": True,
        "light_slots_disabled": int(disabled.sum()),
        "triangles_touched": int(np.count_nonzero(disabled)),
        "triangles_dark": int(np.count_nonzero((before != 0) & (tri["enable"] == 0))),
        "triangles_unperturbed": int(np.count_nonzero(blank & (before != 0))),
    }


def _candidates(cfg, triangles, objects, maps) -> np.ndarray:
    """(T,) the triangles with a light slot the cone test could disable.

    The others keep every light, without the test: a cone's bound of B·L is
    at least ``|B|max · L_z`` (the angle to L cannot shrink below L's own
    tilt), and ``|B|max`` at least the shortest tile length of the map, so a
    light with a colour (k folded in) whose ``L_z`` times that length reaches half an
    intensity LSB keeps a diffuse term. (A map with a tile of skipped texels
    has shortest length 0: every triangle on it is tested.)
    """
    enabled = enabled_slots(cfg, triangles["enable"])
    if not cfg.diffuse_unit:
        return enabled.any(axis=1)
    shortest_of = np.zeros(int(objects.max(initial=0)) + 1)
    for k, cones in maps.items():
        shortest_of[k] = cones.length.min()
    shortest = shortest_of[objects]
    lit_z = decode_signed(triangles["light"][..., 2], cfg.light_bits)
    threshold = half_intensity_lsb(cfg) * (1 + 1e-6)
    keeps = (np.any(triangles["diffuse_color"] != 0, axis=-1)
             & (lit_z * shortest[:, None] >= threshold))
    return np.any(enabled & ~keeps, axis=1)


def light_cycles(stream: FragmentStream, counts=None) -> int:
    """The light loop's cycles for the stream: one per enabled light of each fragment that
    blends, one for a fragment with none or one that it passes unlit (``skip_unperturbed``,
    or every unit switched off).
    ``counts`` is ``fragments_per_triangle(stream)``, if at hand."""
    blending, passed = counts if counts is not None else fragments_per_triangle(stream)
    lights = np.bitwise_count(stream.triangles["enable"]).astype(np.int64)
    return int((blending * np.maximum(lights, 1)).sum() + passed.sum())


def _overlaps(coords, half, pixels):
    """Pieces whose range of doubled sub-pixel ``coords`` (S, 3) reaches into the viewport along
    one axis: some pixel centre of 0 .. pixels-1 (pixel p's at (2p + 1)·half) is at or beyond
    its near end and some at or before its far end (a sliver between two centres counts)."""
    step = 2 * half
    last = (corner_max(coords) - half) // step           # the last centre at or before the far end
    first = -((half - corner_min(coords)) // step)       # the first centre at or after the near end
    return (last >= 0) & (first <= pixels - 1)


def _triangle_counts(frame) -> dict:
    """What became of the input triangles before any per-fragment work: ``offscreen``
    pieces have no pixel centre of the viewport in their bounding box, ``no_fragment``
    ones cover no pixel centre or lose every depth test."""
    s, setup = frame.stats, frame.setup
    width, height = frame.size
    on_screen = _distinct(setup.source[_overlaps(setup.x, setup.half, width) & _overlaps(setup.y, setup.half, height)])
    pieces = _distinct(setup.source)
    drawn = int(s["drawn"])
    return {
        "input": int(s["triangles"]),
        "zero_area": int(s["zero_area"] + s.get("zero_area_window", 0)),
        "culled": int(s.get("culled", 0)),
        "clipped_out": int(s.get("clipped_out", 0)),
        "offscreen": int(len(pieces) - len(on_screen)),
        "no_fragment": int(len(on_screen) - drawn),
        "drawn": drawn,
    }


def frame_skip_report(frame, reference: FragmentStream, culled: FragmentStream | None, cull: dict | None,
                      counts=None, shaded=None) -> dict:
    """What one frame skipped (JSON-ready): ``reference`` is its stream before culling,
    ``culled`` after (None when skipping is off).

    ``counts`` is :func:`fragments_per_triangle` of the whole stream, if the
    reference holds only its triangles; ``shaded`` the same of the fragments
    the model shaded, if it shaded fewer (``model_fast_paths`` counts its work).
    """
    cfg = frame.cfg
    stream = culled if culled is not None else reference
    if counts is None:
        counts = fragments_per_triangle(reference)   # culling changes enables, not fragments
    before, after = light_cycles(reference, counts), light_cycles(stream, counts)
    report = {
        "enabled": culled is not None,
        "triangles": _triangle_counts(frame),
        "light_culling": {**(cull or {"applied": False, "reason": "skipping is off"}),
                          "light_cycles_before": before, "light_cycles": after,
                          "light_cycles_saved": before - after},
    }
    if cfg.skip_unperturbed or cfg.unit_switch:
        # The light loop passes these in one cycle instead of one per enabled light: the unperturbed
        # ones (skip_unperturbed) and, with unit_switch, those that switch every unit off.
        lights = np.bitwise_count(reference.triangles["enable"]).astype(np.int64)
        report["passed_unlit" if cfg.unit_switch else "unperturbed"] = {
            "fragments": int(counts[1].sum()),
            "light_cycles_saved": int((counts[1] * (np.maximum(lights, 1) - 1)).sum())}
    if culled is not None:
        report["model_fast_paths"] = fast_path_work(stream, counts if shaded is None else shaded)
    return report
