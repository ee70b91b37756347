"""Direct3D 6 environment-mapped bump mapping (EMBM).

The lighting lives in an environment map, built from the scene's distant
bump lights for one distant viewer (the camera's axis): a map over the
eye-space normal ``n`` whose texel holds the light that ``n`` receives,

    D(n) = Σ k_i·max(n·L_i, 0)·Lc_i,      S_s(n) = Σ k_i·max(n·H_i, 0)^s·Lc_i

(one specular map per shininess). The map is a sphere map: the coordinate
``c(n) = (n_x, n_y)/√(2(1 + n_z))`` takes every direction but straight
back into the unit disk (the front hemisphere inside radius 1/√2), so a
bump that tilts a silhouette's normal away from the viewer still has a
texel. Per vertex the geometry stage sets the map coordinate ``c`` of the
eye-space vertex normal; per fragment the bump map's perturbation
``(Δu, Δv)`` — the tangential part ``(b_x, b_y)`` of its unit normal, signed
values in [-1, 1] as a du/dv map holds them — moves the interpolated
coordinate by a 2 × 2 matrix ``M``, ``c``'s derivative at the triangle's
normal applied to the frame axes T and B, and the maps are read with
bilinear filtering. Direct3D 6 sets that
matrix per texture stage, not per triangle; a per-triangle one (made by the
geometry stage like the Gouraud engine's bump state) is the generous
reading, without which a curved surface's bumps would be lit from wrong
directions.

What this costs in quality: the perturbation is linear in the coordinate
(right for small bumps, too weak for steep ones),
the maps have ``ENV_MAP_SIZE``² texels, H belongs to one distant viewer,
and lights must be distant and stationary: moving one, or a new
shininess, means rebuilding a map. Per fragment nothing depends on the
number of lights. The other lights come from the Gouraud colour.
"""

from __future__ import annotations

import numpy as np

from gbump.model.engines.attributes import unit
from gbump.model.engines.base import describe
from gbump.model.engines.ops import LOOKUP, TEXTURE, OpCount, Ops, interpolated

__all__ = ["ENGINE", "ENV_MAP_SIZE", "environment_maps", "sample_map", "map_coordinate", "coordinate_derivative"]

ENV_MAP_SIZE = 256


def map_coordinate(n):
    """Sphere-map coordinates (…, 2) of unit eye-space normals (…, 3)."""
    return n[..., :2] / np.sqrt(np.maximum(2 * (1 + n[..., 2:]), 1e-300))


def coordinate_derivative(n, axes):
    """``∂c/∂n`` at the unit eye-space normals ``n`` (N, 3) applied to ``axes`` (N, 3) → (N, 2)."""
    s = np.sqrt(np.maximum(2 * (1 + n[:, 2:]), 1e-300))
    return axes[:, :2] / s - n[:, :2] * axes[:, 2:] / s ** 3


def _map_normals(size):
    """Eye-space unit normals (size, size, 3) at the texel centres (row = y, column = x);
    texels outside the unit disk hold the rim's direction, straight back."""
    centres = (np.arange(size) + 0.5) / size * 2 - 1
    y, x = np.meshgrid(centres, centres, indexing="ij")
    r2 = np.minimum(x * x + y * y, 1.0)
    scale = 2 * np.sqrt(1 - r2)
    return np.stack([x * scale, y * scale, 1 - 2 * r2], -1)


def environment_maps(attrs, shininess_values, size=ENV_MAP_SIZE):
    """The diffuse map (size, size, 3) and one specular map per shininess, for the frame's view."""
    rotation = attrs.frame.view.view[:3, :3]
    normals = _map_normals(size).reshape(-1, 3) @ rotation   # eye → world
    viewer = attrs.frame.view.backward
    diffuse = np.zeros((len(normals), 3))
    specular = {s: np.zeros((len(normals), 3)) for s in shininess_values}
    for l_vec, color, k in zip(attrs.light_direction, attrs.light_color, attrs.light_k):
        diffuse += np.clip(normals @ l_vec, 0, 1)[:, None] * (k * color)
        x = np.clip(normals @ unit(l_vec + viewer), 0, 1)
        for s, acc in specular.items():
            acc += np.power(x, s)[:, None] * (k * color)
    shape = (size, size, 3)
    return diffuse.reshape(shape), {s: acc.reshape(shape) for s, acc in specular.items()}


def sample_map(values, coords):
    """Bilinear read of ``values`` (size, size, C) at map coordinates (N, 2) in [-1, 1], clamped to the edge."""
    size = values.shape[0]
    p = np.clip((coords + 1) / 2 * size - 0.5, 0.0, size - 1.0)
    p0 = np.minimum(np.floor(p).astype(np.int64), size - 2)
    f = p - p0
    x0, y0 = p0[:, 0], p0[:, 1]
    fx, fy = f[:, :1], f[:, 1:]
    top = values[y0, x0] * (1 - fx) + values[y0, x0 + 1] * fx
    bottom = values[y0 + 1, x0] * (1 - fx) + values[y0 + 1, x0 + 1] * fx
    return top * (1 - fy) + bottom * fy


def shade(attrs):
    to_eye = attrs.frame.view.view[:3, :3]
    geo = attrs.frame.prepared.geometry
    coords = attrs.interpolate(map_coordinate(geo.normals @ to_eye.T))
    t, b, n = (axis @ to_eye.T for axis in attrs.face_frame)
    du, dv = attrs.bump[:, :1], attrs.bump[:, 1:2]
    coords = coords + du * coordinate_derivative(n, t) + dv * coordinate_derivative(n, b)
    values = np.unique(attrs.shininess)
    diffuse_map, specular_maps = environment_maps(attrs, values)
    acc_d = sample_map(diffuse_map, coords) * attrs.diffuse
    acc_s = np.zeros_like(acc_d)
    for s in values:
        sel = np.flatnonzero(attrs.shininess == s)
        acc_s[sel] = sample_map(specular_maps[s], coords[sel]) * attrs.specular[sel]
    return acc_d, acc_s


OPS = Ops(
    fragment_terms=(
        ("interpolate the map coordinate", interpolated(2)),
        ("read (Δu, Δv)", LOOKUP),
        ("2 × 2 matrix · (Δu, Δv)", OpCount(mul=4)),
        ("read diffuse and specular maps", LOOKUP * 2),
        ("× material colours", OpCount(mul=6)),
        ("texture", TEXTURE),
    ),
    light_terms=(),
)

ENGINE = describe("d3d6", OPS, shade, env_map_size=ENV_MAP_SIZE)
