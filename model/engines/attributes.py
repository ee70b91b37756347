"""What a rasterizer can hand a per-pixel bump engine: the fragments' attributes.

The surveyed engines (section 3 of the paper) all shade per fragment from
attributes interpolated over the triangle. :class:`FragmentAttributes`
gathers them once for a :class:`~gbump.model.pipeline.render.Frame`, in float64, with
the same coverage and visibility as the Gouraud bump engine and the ``ideal``
rendering (one rasterization):

- perspective-correct barycentrics over each fragment's input triangle, and
  :meth:`~FragmentAttributes.interpolate` for any per-vertex value;
- position, unit shading normal (interpolated vertex normals) and the
  per-pixel view vector;
- the bump map's tangent-space normal with the scene's filter (a
  ``cylinder`` map, which bakes a flat facet's missing curvature into the
  map for an engine with a flat frame, is the unperturbed (0, 0, 1) here:
  an engine with interpolated normals already has that curvature, as in the
  ``ideal`` rendering), the texel, the material;
- per vertex: the unit surface derivatives ``Pu``, ``Pv`` (the mean
  direction of the adjacent triangles' derivatives along u and v) and the
  orthonormal tangent frame of :func:`~gbump.model.pipeline.geometry.vertex_frames`.

Heights in a bump map are in units of one tile's side (Equation 2 in tile
coordinates), so every engine takes ``Pu`` and ``Pv`` at unit length: their
lengths would rescale every bump by the tile's size in the world.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from gbump.model.pipeline.geometry import vertex_frames
from gbump.model.scene.lighting import opengl_lighting

__all__ = ["FragmentAttributes", "unit", "unit_or", "dot", "accumulate", "world_lighting"]

_TINY = 1e-12


def unit(v):
    """Rows of ``v`` scaled to length 1 (zero rows stay zero)."""
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)


def unit_or(v, fallback):
    """``unit(v)``, with ``fallback`` (unit rows) where ``v`` has no direction."""
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(length > _TINY, v / np.maximum(length, 1e-300), fallback)


def dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def _triangle_derivatives(positions, uvs, triangles):
    """Surface derivatives ``Pu``, ``Pv`` (T, 3) of each triangle from positions and UVs."""
    p, uv = positions[triangles], uvs[triangles]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    inv = np.where(np.abs(det) > _TINY, 1.0 / np.where(np.abs(det) > _TINY, det, 1.0), 0.0)[:, None]
    return (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv, (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv


class FragmentAttributes:
    """Per-fragment attributes of one frame (see the module's docstring).

    Attributes
    ----------
    frame : Frame
    corners : int64 (N, 3)   vertex indices of each fragment's triangle
    weights : float64 (N, 3)   perspective-correct barycentrics over those vertices
    object : int64 (N,)   each fragment's object
    position, normal, view : float64 (N, 3)   world position, unit shading normal, unit view vector
    bump : float64 (N, 3)   tangent-space bump normal (x along Pu, y along Pv)
    texel, diffuse, specular : float64 (N, 3)
    shininess : float64 (N,)
    light_direction, light_color : float64 (L, 3)   the bump lights (distant)
    light_k : float64 (L,)
    """

    def __init__(self, frame):
        prepared = frame.prepared
        geo, scene = prepared.geometry, prepared.scene
        self.frame, self.cfg, self.scene = frame, frame.cfg, scene
        self.corners = geo.triangles[frame.source]
        self.weights = frame.weights()
        self.object = geo.triangle_object[frame.source]
        self.position = self.interpolate(geo.positions)
        self.normal = unit(self.interpolate(geo.normals))
        self.view = frame.view.view_vectors(self.position)
        n = len(self.position)
        self.bump = np.tile([0.0, 0.0, 1.0], (n, 1))
        self.texel = np.ones((n, 3))
        self.diffuse, self.specular, self.shininess = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n)
        for k, obj in enumerate(geo.objects):
            sel = np.flatnonzero(self.object == k)
            uv = frame.uv[sel]
            if obj.bump.pattern != "cylinder":
                self.bump[sel] = prepared.bump_maps[k].sample(uv)
            if prepared.textures[k] is not None:
                self.texel[sel] = prepared.textures[k].sample(uv)
            m = obj.material
            self.diffuse[sel], self.specular[sel], self.shininess[sel] = m.diffuse, m.specular, m.shininess
        lights = scene.bump_lights
        self.light_direction = np.array([light.direction for light in lights], dtype=np.float64).reshape(-1, 3)
        self.light_color = np.array([light.color for light in lights], dtype=np.float64).reshape(-1, 3)
        self.light_k = np.array([light.k for light in lights], dtype=np.float64)

    def __len__(self):
        return len(self.position)

    def interpolate(self, per_vertex):
        """Per-vertex values (V, ...) at every fragment (N, ...)."""
        values = np.asarray(per_vertex)[self.corners]
        return np.einsum("nk,nk...->n...", self.weights, values)

    @cached_property
    def face_frame(self):
        """The flat bump frame (T, B, N) of each fragment's triangle (the Gouraud engine's), each (N, 3)."""
        frames = self.frame.prepared.frames
        return tuple(f[self.frame.source] for f in frames[:3])

    @cached_property
    def vertex_derivatives(self):
        """Unit ``Pu``, ``Pv`` per vertex (each (V, 3)); the tangent frame where no triangle defines them."""
        prepared = self.frame.prepared
        geo = prepared.geometry
        pu, pv = _triangle_derivatives(geo.positions, geo.uvs, geo.triangles)
        use = ~(prepared.frames[3] | prepared.frames[4])
        su, sv = np.zeros_like(geo.positions), np.zeros_like(geo.positions)
        for corner in range(3):
            np.add.at(su, geo.triangles[use, corner], unit(pu[use]))
            np.add.at(sv, geo.triangles[use, corner], unit(pv[use]))
        t, b, _ = self.vertex_frame
        return unit_or(su, t), unit_or(sv, b)

    @cached_property
    def vertex_frame(self):
        """Orthonormal (T, B, N) per vertex (each (V, 3)), the vertex's tangent space."""
        prepared = self.frame.prepared
        return vertex_frames(prepared.geometry, prepared.tangents)

    @cached_property
    def vertex_view(self):
        """Unit view vector (V, 3) at every vertex."""
        return self.frame.view.view_vectors(self.frame.prepared.geometry.positions)

    @cached_property
    def gouraud(self):
        """The Gouraud colour of the other lights, screen-linear from the vertices (the engine's)."""
        return self.frame.gouraud()

    @cached_property
    def pixel_lighting(self):
        """The other lights lit per pixel with the unperturbed normal (the ``ideal`` rendering's)."""
        scene = self.scene
        ambient = np.asarray(scene.ambient) + sum(np.asarray(light.ambient) for light in scene.bump_lights)
        out = np.zeros((len(self), 3))
        for k, obj in enumerate(self.frame.prepared.geometry.objects):
            sel = np.flatnonzero(self.object == k)
            out[sel] = opengl_lighting(self.position[sel], self.normal[sel], self.view[sel], obj.material,
                                       scene.gouraud_lights, ambient)
        return np.clip(out, 0.0, 1.0)


def accumulate(attrs: FragmentAttributes, normal, light_vectors, half_vectors):
    """The paper's sums ``Σ fd·k·Lc·Md`` and ``Σ fs·k·Lc·Ms`` (each (N, 3)).

    ``light_vectors[i]`` and ``half_vectors[i]`` are light i's L and H, (N, 3)
    or (3,), in the same space as ``normal``; ``fd = max(N·L, 0)``,
    ``fs = max(N·H, 0)^s``, both at most 1.
    """
    acc_d = np.zeros((len(attrs), 3))
    acc_s = np.zeros((len(attrs), 3))
    for i, (l_vec, h_vec) in enumerate(zip(light_vectors, half_vectors)):
        color = attrs.light_k[i] * attrs.light_color[i]
        fd = np.clip(dot(normal, l_vec), 0.0, 1.0)
        fs = np.power(np.clip(dot(normal, h_vec), 0.0, 1.0), attrs.shininess)
        acc_d += fd[:, None] * color * attrs.diffuse
        acc_s += fs[:, None] * color * attrs.specular
    return acc_d, acc_s


def world_lighting(attrs: FragmentAttributes, normal):
    """:func:`accumulate` for a world-space normal with per-pixel L (distant) and H (local viewer)."""
    lights = list(attrs.light_direction)
    halves = [unit(l_vec + attrs.view) for l_vec in lights]
    return accumulate(attrs, normal, lights, halves)
