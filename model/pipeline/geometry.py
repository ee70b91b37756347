"""The geometry stage: world-space meshes, Gouraud vertex colours, bump states.

Per vertex: the Gouraud colour from the lights that do not react to the bump
map (OpenGL lighting, clamped to [0, 1] as OpenGL clamps vertex colours).

Per triangle (section 5.4.3): the bump vector space. ``Pu`` and ``Pv`` are
the surface derivatives along u and v from the triangle's positions and UVs;
``N`` is the triangle's face normal, ``T`` is ``Pu`` made orthogonal to ``N``
and ``B = ±N × T`` on ``Pv``'s side. Each bump light's L and H go into that
frame as ``(T·X, B·X, N·X)``: the triangle's bump state. Zero-area triangles
are skipped (counted); triangles with degenerate UVs (``Pu``, ``Pv`` not
defined, or ``Pu`` along ``N``) get a defined frame, ``T`` the world axis
least aligned with ``N`` made orthogonal to it (counted). No NaN can arise.
"""

from __future__ import annotations

import numpy as np

from gbump.model.values import holder
from gbump.model.scene.camera import View
from gbump.model.config import EngineConfig
from gbump.model.scene.lighting import opengl_lighting
from gbump.model.spec.records import fill, float_triangle_dtype

__all__ = ["SceneGeometry", "bump_frames", "vertex_colors", "float_bump_states", "triangle_view_vectors",
           "vertex_frames", "vertex_tangents"]

_TINY = 1e-12


@holder
class SceneGeometry:
    """All objects of a scene in world space, concatenated in scene order.

    Attributes
    ----------
    positions, normals : float64 (V, 3)
    uvs : float64 (V, 2)
    triangles : int64 (T, 3)
    vertex_object, triangle_object : int64 (V,), (T,)
    objects : list of the scene's objects (materials, culling)
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    triangles: np.ndarray
    vertex_object: np.ndarray
    triangle_object: np.ndarray
    objects: list


def bump_frames(positions, uvs, triangles):
    """Orthonormal (T, B, N) per triangle (each (T, 3)) and the masks zero_area, degenerate_uv."""
    p = positions[triangles]
    uv = uvs[triangles]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    cross = np.cross(e1, e2)
    area = np.linalg.norm(cross, axis=1)
    scale = np.maximum(np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), _TINY)
    zero_area = area <= 1e-12 * scale
    n = cross / np.where(zero_area, 1.0, area)[:, None]
    n[zero_area] = (0.0, 0.0, 1.0)
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(det) > _TINY
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[:, None]
    pu = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv
    pv = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv
    t = pu - np.einsum("ij,ij->i", pu, n)[:, None] * n
    t_len = np.linalg.norm(t, axis=1)
    degenerate_uv = ~ok | (t_len <= 1e-9 * np.maximum(np.linalg.norm(pu, axis=1), _TINY))
    t = t / np.where(degenerate_uv, 1.0, t_len)[:, None]
    if degenerate_uv.any():
        t[degenerate_uv] = _any_perpendicular(n[degenerate_uv])
    b = np.cross(n, t)
    flip = np.einsum("ij,ij->i", b, pv) < 0
    b[flip] = -b[flip]
    return t, b, n, zero_area, degenerate_uv & ~zero_area


def _any_perpendicular(n):
    axis = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    t = axis - np.einsum("ij,ij->i", axis, n)[:, None] * n
    return t / np.linalg.norm(t, axis=1, keepdims=True)


def vertex_colors(geo: SceneGeometry, view: View, scene) -> np.ndarray:
    """Gouraud colour (V, 3) in [0, 1] of every vertex, per object's material."""
    colors = np.zeros_like(geo.positions)
    ambient = np.asarray(scene.ambient) + sum(np.asarray(light.ambient) for light in scene.bump_lights)
    lights = scene.gouraud_lights
    for k, obj in enumerate(geo.objects):
        sel = geo.vertex_object == k
        pts = geo.positions[sel]
        colors[sel] = opengl_lighting(pts, geo.normals[sel], view.view_vectors(pts), obj.material, lights, ambient)
    return np.clip(colors, 0.0, 1.0)


def triangle_view_vectors(geo: SceneGeometry, view: View, selected) -> np.ndarray:
    """The parallel viewer: one V per triangle (its centroid's view vector)."""
    centroids = geo.positions[geo.triangles[selected]].mean(axis=1)
    return view.view_vectors(centroids)


def vertex_frames(geo: SceneGeometry, tangents):
    """Orthonormal (T, B, N) per vertex (each (V, 3)) from the vertex normal and u/v tangents,
    the bump space of interpolated light and half vectors."""
    n = geo.normals
    t = tangents[0] - np.einsum("ij,ij->i", tangents[0], n)[:, None] * n
    length = np.linalg.norm(t, axis=1)
    bad = length <= 1e-12
    t = t / np.where(bad, 1.0, length)[:, None]
    if bad.any():
        t[bad] = _any_perpendicular(n[bad])
    b = np.cross(n, t)
    flip = np.einsum("ij,ij->i", b, tangents[1]) < 0
    b[flip] = -b[flip]
    return t, b, n


def _in_frame(frame, vectors):
    """Vectors (M, 3) in the orthonormal frames (T, B, N) (each (M, 3)) → (M, 3)."""
    return np.stack([np.einsum("ij,ij->i", axis, vectors) for axis in frame], 1)


def float_bump_states(cfg: EngineConfig, geo: SceneGeometry, view: View, scene, frames, selected,
                      tangents=None):
    """Float bump-state records (``float_triangle_dtype``) of the triangles ``selected``.

    With interpolated light or half vectors (``cfg``), the records also carry
    each vector at the three vertices, in the vertex's own frame
    (:func:`vertex_frames`), with the vertex's view vector for H.
    """
    n_slots, lights = cfg.n_lights, scene.bump_lights
    count, used = len(selected), len(lights)
    frame = tuple(f[selected] for f in frames[:3])
    views = triangle_view_vectors(geo, view, selected)
    objects = geo.triangle_object[selected]
    l_world = np.array([light.direction for light in lights]).reshape(used, 3)
    h_world = l_world[None] + views[:, None]
    h_world /= np.maximum(np.linalg.norm(h_world, axis=2, keepdims=True), 1e-300)
    light = np.zeros((count, n_slots, 3))
    half = np.zeros((count, n_slots, 3))
    for c, axis in enumerate(frame):
        light[:, :used, c] = axis @ l_world.T
        half[:, :used, c] = np.einsum("tc,tlc->tl", axis, h_world)
    # Each light's k is constant over the frame: folded into its colours here, once, it costs the
    # engine no multiplier and no register (the colour's rounding takes k's, docs/numerics.md).
    colors = np.array([light.k * np.asarray(light.color) for light in lights]).reshape(used, 3)
    diffuse_of = np.array([obj.material.diffuse for obj in geo.objects])
    specular_of = np.array([obj.material.specular for obj in geo.objects])
    diffuse = np.zeros((count, n_slots, 3))
    specular = np.zeros((count, n_slots, 3))
    diffuse[:, :used] = (colors[None] * diffuse_of[:, None])[objects]
    specular[:, :used] = (colors[None] * specular_of[:, None])[objects]
    tri = fill("bump_state", np.zeros(count, dtype=float_triangle_dtype(cfg)),
               light=light, half=half, diffuse_color=diffuse, specular_color=specular,
               enable=(1 << len(lights)) - 1,
               shininess=np.array([obj.material.shininess for obj in geo.objects])[objects])
    names = tri.dtype.names
    if "light_vertex" in names or "half_vertex" in names:
        _vertex_vectors(tri, geo, view, lights, vertex_frames(geo, tangents), selected)
    return tri


def _vertex_vectors(tri, geo, view, lights, vframes, selected):
    corners = geo.triangles[selected]
    for j in range(3):
        vertex = corners[:, j]
        frame = tuple(f[vertex] for f in vframes)
        views = view.view_vectors(geo.positions[vertex])
        for slot, bump_light in enumerate(lights):
            l_world = np.broadcast_to(np.asarray(bump_light.direction), views.shape)
            if "light_vertex" in tri.dtype.names:
                tri["light_vertex"][:, slot, j] = _in_frame(frame, l_world)
            if "half_vertex" in tri.dtype.names:
                tri["half_vertex"][:, slot, j] = _in_frame(frame, _unit(l_world + views))


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)


def vertex_tangents(positions, triangles, frames):
    """Per-vertex tangent directions (V, 3) along u and v: the sum of the adjacent
    triangles' orthonormal T and B (for the ``ideal`` rendering's per-pixel frame)."""
    t, b = frames[0], frames[1]
    use = ~(frames[3] | frames[4])
    tu = np.zeros_like(positions)
    tv = np.zeros_like(positions)
    for corner in range(3):
        np.add.at(tu, triangles[use, corner], t[use])
        np.add.at(tv, triangles[use, corner], b[use])
    return tu, tv
