"""The ``ideal`` rendering: per-pixel Phong with Blinn bump mapping, in float64.

The quality reference for the engine. Same coverage and visibility as the
engine (one rasterization), but per pixel:

- position, normal and the u/v tangents interpolated perspective-correctly
  from the vertices; the tangent frame made orthonormal per pixel
  (``T`` from the u tangent, ``B = ±N × T`` on the v tangent's side);
- the bump normal of the map (the map's exact normals, not the palette,
  with the scene's filter) taken to world space in that frame (a
  ``cylinder`` map, which bakes the smooth surface's normals into the map,
  is the plain interpolated normal here):
  ``N' = normalize(b_x·T + b_y·B + b_z·N)`` (Blinn's perturbation with
  orthonormal ``Pu``, ``Pv``, i.e. Equation 1 with k = 1);
- bump lights with per-pixel ``L`` (distant) and per-pixel ``H`` from the
  per-pixel view vector, blended with the paper's equation and pipeline
  order (``fd = max(N'·L, 0)``, ``fs = max(N'·H, 0)^s``);
- the other lights by OpenGL's equation per pixel, with the interpolated
  (unperturbed) normal: they do not react to the bump map, as in the engine;
- a blending unit that the scene switches off for a fragment
  (``model/pipeline/unit_switch.py``) adds nothing to it, as in the engine.

What remains different from the engine is exactly the engine's
simplifications: Gouraud instead of Phong, constant L and H and a flat frame
per triangle, and the quantizations of the fixed mode.
"""

from __future__ import annotations

import numpy as np

from gbump.model.pipeline.unit_switch import fragment_switches
from gbump.model.spec.fragment import combine_float
from gbump.model.scene.lighting import opengl_lighting

__all__ = ["ideal_colors"]


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)


def _pixel_frames(n, tu, tv):
    t = tu - np.einsum("ij,ij->i", tu, n)[:, None] * n
    bad = np.linalg.norm(t, axis=1) <= 1e-12
    if bad.any():
        axis = np.eye(3)[np.argmin(np.abs(n[bad]), axis=1)]
        t[bad] = axis - np.einsum("ij,ij->i", axis, n[bad])[:, None] * n[bad]
    t = _unit(t)
    b = np.cross(n, t)
    flip = np.einsum("ij,ij->i", b, tv) < 0
    b[flip] = -b[flip]
    return t, b


def ideal_colors(frame) -> np.ndarray:
    """Float colours (N, 3) of the frame's fragments."""
    prepared, cfg = frame.prepared, frame.cfg
    geo, scene = prepared.geometry, prepared.scene
    corners = geo.triangles[frame.source]
    w = frame.weights()[:, :, None]
    points = (w * geo.positions[corners]).sum(1)
    normals = _unit((w * geo.normals[corners]).sum(1))
    tu = (w * prepared.tangents[0][corners]).sum(1)
    tv = (w * prepared.tangents[1][corners]).sum(1)
    t, b = _pixel_frames(normals, tu, tv)
    views = frame.view.view_vectors(points)
    ambient = np.asarray(scene.ambient) + sum(np.asarray(light.ambient) for light in scene.bump_lights)
    out = np.zeros((len(points), 3))
    obj_of = geo.triangle_object[frame.source]
    switches = fragment_switches(frame)
    for k, obj in enumerate(geo.objects):
        sel = np.flatnonzero(obj_of == k)
        if not len(sel):
            continue
        m = obj.material
        if obj.bump.pattern == "cylinder":
            # A baked map stands in for the smooth surface's own normals, which the
            # interpolated vertex normals already are: its ideal is the plain surface.
            bump = np.tile([0.0, 0.0, 1.0], (len(sel), 1))
        else:
            bump = prepared.bump_maps[k].sample(frame.uv[sel])
        perturbed = _unit(bump[:, :1] * t[sel] + bump[:, 1:2] * b[sel] + bump[:, 2:] * normals[sel])
        gouraud = np.clip(opengl_lighting(points[sel], normals[sel], views[sel], m, scene.gouraud_lights, ambient), 0, 1)
        acc_d = np.zeros((len(sel), 3))
        acc_s = np.zeros((len(sel), 3))
        for light in scene.bump_lights:
            l_vec = np.asarray(light.direction)
            lc = np.asarray(light.color)
            if cfg.diffuse_unit:
                fd = np.clip(perturbed @ l_vec, 0.0, 1.0)
                acc_d += (fd * light.k)[:, None] * lc * np.asarray(m.diffuse)
            if cfg.specular_unit:
                h = _unit(l_vec + views[sel])
                fs = np.power(np.clip(np.einsum("ij,ij->i", perturbed, h), 0.0, 1.0), m.shininess)
                acc_s += (fs * light.k)[:, None] * lc * np.asarray(m.specular)
        for name, acc in (("diffuse_off", acc_d), ("specular_off", acc_s)):
            if name in switches:
                acc[switches[name][sel]] = 0.0
        texture = prepared.textures[k]
        texels = texture.sample(frame.uv[sel]) if texture is not None else np.ones((len(sel), 3))
        out[sel] = combine_float(cfg, gouraud, texels, acc_d, acc_s)
    return out
