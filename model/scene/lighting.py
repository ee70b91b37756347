"""OpenGL fixed-function lighting (the Gouraud colour's lights), on whole arrays.

For each point with unit normal N and unit view vector V:

    C = E + A_global·M_a + Σ_lights att·spot·(A_l·M_a + max(N·L, 0)·C_l·M_d
                                              + [N·L > 0]·max(N·H, 0)^s·C_l·M_s)

with ``H = (L + V)/|L + V|``, ``att = 1/(c + l·d + q·d²)`` (1 for distant
lights), and ``spot = max(−L·D, 0)^exponent`` inside the cut-off cone, 0
outside (1 for lights that are not spots). The engine evaluates this per
vertex; the ``ideal`` rendering evaluates it per pixel. The caller clamps.
"""

from __future__ import annotations

import numpy as np

from gbump.model.scene.description import DistantLight, Material, SpotLight

__all__ = ["opengl_lighting", "light_vectors"]


def light_vectors(light, points):
    """Unit L (N, 3) towards the light and the attenuation·spot factor (N,)."""
    if isinstance(light, DistantLight):
        return np.broadcast_to(np.asarray(light.direction), points.shape), np.ones(len(points))
    to_light = np.asarray(light.position) - points
    d = np.linalg.norm(to_light, axis=1)
    safe = np.where(d > 0, d, 1.0)
    l_vec = to_light / safe[:, None]
    c, lin, q = light.attenuation
    factor = 1.0 / (c + lin * d + q * d * d)
    if isinstance(light, SpotLight):
        cos_angle = -(l_vec @ np.asarray(light.direction))
        inside = cos_angle >= np.cos(np.radians(light.cutoff))
        factor = factor * np.where(inside, np.maximum(cos_angle, 0.0) ** light.exponent, 0.0)
    return l_vec, factor


def opengl_lighting(points, normals, views, material: Material, lights, global_ambient):
    """Unclamped colour (N, 3) of ``points`` lit by ``lights`` (any kind)."""
    ma = np.asarray(material.ambient_color)
    md, ms = np.asarray(material.diffuse), np.asarray(material.specular)
    color = np.asarray(material.emission) + np.asarray(global_ambient) * ma
    color = np.broadcast_to(color, (len(points), 3)).copy()
    for light in lights:
        l_vec, factor = light_vectors(light, points)
        n_dot_l = np.einsum("ij,ij->i", normals, l_vec)
        diffuse = np.maximum(n_dot_l, 0.0)
        h = l_vec + views
        h /= np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-300)
        n_dot_h = np.maximum(np.einsum("ij,ij->i", normals, h), 0.0)
        specular = np.where(n_dot_l > 0, np.power(n_dot_h, material.shininess), 0.0)
        lc = np.asarray(light.color)
        term = np.asarray(light.ambient) * ma + diffuse[:, None] * lc * md + specular[:, None] * lc * ms
        color += factor[:, None] * term
    return color
