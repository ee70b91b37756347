"""The fragment stream of a frame, or of any run of its fragments: triangle records, then fragments.

The triangle records are made for the triangles that draw a fragment
(``drawn_sources``), in stream order; each fragment's record depends on the
fragment alone (its piece, pixel and span), so that a part of a frame gives
the same records as the whole frame gives for those fragments.
"""

from __future__ import annotations

import numpy as np

from gbump.model.pipeline.color_dda import dda_colors, dda_setup
from gbump.model.pipeline.geometry import float_bump_states
from gbump.model.pipeline.unit_switch import fragment_switches
from gbump.model.spec.fixedpoint import signed_code, unorm_code
from gbump.model.spec.quantize import bary_code, quantize_triangles
from gbump.model.spec.record_fields import interpolates
from gbump.model.spec.records import fill, float_fragment_dtype, fragment_dtype

__all__ = ["run_starts", "drawn_sources", "triangle_numbers", "float_triangles", "fixed_triangles",
           "fragment_parts", "fixed_fragments", "float_fragments"]


def run_starts(sorted_values) -> np.ndarray:
    """Indices where a run of equal values starts in a non-decreasing array."""
    if not len(sorted_values):
        return np.zeros(0, np.int64)
    return np.flatnonzero(np.concatenate([[True], sorted_values[1:] != sorted_values[:-1]]))


def drawn_sources(source) -> np.ndarray:
    """The input triangles of the stream's triangles: the runs of the fragments' ``source``."""
    return source[run_starts(source)]


def triangle_numbers(source) -> np.ndarray:
    """Each fragment's triangle in the stream (0, 1, … along the runs of ``source``)."""
    first = run_starts(source)
    return np.repeat(np.arange(len(first)), np.diff(np.append(first, len(source))))


def float_triangles(prepared, view, used) -> np.ndarray:
    """Float bump states of the input triangles ``used``."""
    return float_bump_states(prepared.cfg, prepared.geometry, view, prepared.scene, prepared.frames, used,
                             prepared.tangents)


def fixed_triangles(prepared, float_tri, used):
    """(triangle records, power tables, palette codes) of the fixed stream of ``used``."""
    tri, tables = quantize_triangles(prepared.cfg, float_tri)
    palette = None
    if prepared.palettes is not None:
        palette = np.stack([p.codes for p in prepared.palettes])
        if len(palette) == 1:
            palette = palette[0]
        else:
            tri["palette"] = np.asarray(prepared.palette_of)[prepared.geometry.triangle_object[used]]
    return tri, tables, palette


def fragment_parts(frame, mode: str):
    """What both engine modes share per fragment: normals, palette indices, texels.

    Float normals are made only where they are used: the float mode, the
    direct mode (whose codes quantize them) and the skip test.
    """
    prepared, cfg = frame.prepared, frame.cfg
    geo = prepared.geometry
    n = len(frame.source)
    palette_mode = prepared.palettes is not None
    want_normals = mode == "float" or not palette_mode or cfg.skip_unperturbed
    normals = np.empty((n, 3)) if want_normals else None
    indices = np.zeros(n, dtype=np.int64) if palette_mode else None
    texels = None
    single = len(geo.objects) == 1
    obj_of = None if single else geo.triangle_object.take(frame.source)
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
    return normals, indices, texels


def fixed_fragments(frame, triangle_index, normals, indices, texels, dda=None, gouraud=None) -> np.ndarray:
    """The fixed fragment records (``fragment_dtype``) of the frame's fragments.

    ``dda`` is the colour DDA's set-up of the frame's pieces, if at hand (``dda_setup``);
    ``gouraud`` the fragments' Gouraud codes (N, 3), if already made from it.
    """
    cfg = frame.cfg
    frag = np.zeros(len(triangle_index), dtype=fragment_dtype(cfg))
    frag["triangle"] = triangle_index
    frag["x"], frag["y"] = frame.fragments.x, frame.fragments.y
    if gouraud is None:
        if dda is None:
            dda = dda_setup(cfg, frame.setup, frame.corner_colors)
        gouraud = dda_colors(cfg, frame.setup, frame.spans, frame.fragments, dda)
    frag["gouraud"] = gouraud
    frag["texel"] = cfg.color_max if texels is None else unorm_code(texels, cfg.color_max)
    if interpolates(cfg):
        frag["bary"] = bary_code(frame.weights(), cfg.interp_frac_bits)
    if indices is not None:
        frag["index"] = indices
    else:
        frag["normal"] = signed_code(normals, cfg.normal_bits)
    return fill("fragment", frag, **fragment_switches(frame))


def float_fragments(frame, triangle_index, normals, texels) -> np.ndarray:
    """The float fragment records (``float_fragment_dtype``) of the frame's fragments."""
    cfg = frame.cfg
    frag = np.zeros(len(triangle_index), dtype=float_fragment_dtype(cfg))
    frag["triangle"] = triangle_index
    frag["x"], frag["y"] = frame.fragments.x, frame.fragments.y
    frag["gouraud"] = frame.gouraud()
    frag["texel"] = 1.0 if texels is None else texels
    frag["normal"] = normals
    if interpolates(cfg):
        frag["bary"] = frame.weights()
    return fill("fragment", frag, **fragment_switches(frame))
