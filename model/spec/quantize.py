"""From float records to the engine's codes: what the geometry stage sends.

The rasterizer quantizes its own Gouraud colours through the colour DDA; these
functions quantize everything else a float stream holds, with the rounding
of ``fixedpoint`` (half up, symmetric saturation for signed codes).
"""

from __future__ import annotations

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.spec.fixedpoint import signed_code, unorm_code
from gbump.model.spec.power_table import power_table
from gbump.model.spec.records import FloatFragmentStream, FragmentStream, fill, fragment_dtype, triangle_dtype

__all__ = ["quantize_triangles", "quantize_fragments", "quantize_stream", "table_per_shininess", "bary_code"]


def table_per_shininess(cfg: EngineConfig, shininess):
    """Power tables for the distinct shininess values, and each triangle's table index."""
    values, index = np.unique(np.asarray(shininess, dtype=np.float64), return_inverse=True)
    tables = np.array([power_table(cfg, s) for s in values], dtype=np.int64).reshape(len(values), cfg.power_entries)
    return tables, index.astype(np.int32)


def _finite(records, what: str):
    """Refuse NaN or infinity in any float field: a code made from one would be garbage."""
    for name in records.dtype.names:
        values = records[name]
        if values.dtype.kind == "f" and not np.all(np.isfinite(values)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(values.reshape(len(values), -1)), axis=1))[0])
            raise GbumpError(f"float stream: {what} {bad} has a NaN or infinite '{name}'")


def quantize_triangles(cfg: EngineConfig, float_triangles):
    """Fixed bump states, power tables and table indices from float bump states."""
    ft = float_triangles
    _finite(ft, "triangle")
    tri = np.zeros(len(ft), dtype=triangle_dtype(cfg))
    codes = {"enable": ft["enable"]}
    for name in ("light", "half", "light_vertex", "half_vertex"):
        if name in ft.dtype.names:
            codes[name] = signed_code(ft[name], cfg.vector_bits_of(name.removesuffix("_vertex")))
    for name in ("diffuse_color", "specular_color"):
        if name in ft.dtype.names:
            codes[name] = unorm_code(ft[name], cfg.color_max)
    fill("bump_state", tri, **codes)
    tables, tri["power_table"] = table_per_shininess(cfg, ft["shininess"])
    return tri, tables


def quantize_fragments(cfg: EngineConfig, float_fragments, palette_indices=None):
    """Fixed fragments: Gouraud colour and texel to codes, normals to codes (or palette indices)."""
    ff = float_fragments
    _finite(ff, "fragment")
    frag = np.zeros(len(ff), dtype=fragment_dtype(cfg))
    for name in ("triangle", "x", "y"):
        frag[name] = ff[name]
    frag["gouraud"] = unorm_code(ff["gouraud"], cfg.color_max)
    frag["texel"] = unorm_code(ff["texel"], cfg.color_max)
    for name in ("diffuse_off", "specular_off"):
        if name in frag.dtype.names:
            frag[name] = ff[name]
    if "bary" in frag.dtype.names:
        frag["bary"] = bary_code(ff["bary"], cfg.interp_frac_bits)
    if cfg.normal_source == "direct":
        frag["normal"] = signed_code(ff["normal"], cfg.normal_bits)
    else:
        frag["index"] = palette_indices
    return frag


def bary_code(bary, bits: int):
    """Barycentric weights to codes that are non-negative and sum to exactly 2**bits."""
    one = 1 << bits
    w = np.floor(np.clip(np.asarray(bary, dtype=np.float64), 0.0, 1.0) * one + 0.5).astype(np.int64)
    w0 = w[:, 0]
    w1 = np.minimum(w[:, 1], one - w0)
    return np.stack([w0, w1, one - w0 - w1], axis=1)


def quantize_stream(float_stream: FloatFragmentStream, palette=None, palette_indices=None) -> FragmentStream:
    cfg = float_stream.cfg
    tri, tables = quantize_triangles(cfg, float_stream.triangles)
    frag = quantize_fragments(cfg, float_stream.fragments, palette_indices)
    return FragmentStream(cfg, tri, frag, tables, palette)
