"""Skipping what a scene does not need, without changing a single output bit.

The light-loop controller spends one cycle per enabled light per fragment, so
a light that cannot add anything to any fragment of a triangle is worth
disabling in that triangle's bump state. Whether it can is decided per
triangle from a *cone* that holds every bump normal the triangle can sample:
``cos_theta`` (the cosine of the largest tilt from (0, 0, 1)) and
``norm_max`` (the largest normal length, for codes), computed per tile of the
bump map and gathered over the tiles a triangle's UVs cover.

For a vector V at angle φ from z, every normal B in the cone satisfies
``B·V <= norm_max · |V| · cos(max(0, φ - θ))`` (plus ``slack · |V|`` when the
normals are quantized after the cone was measured). A light is disabled only
if that bound makes its diffuse intensity round to 0 *and* its power-table
address reach only zero entries — then its contribution is exactly 0 in the
fixed-point stage, so the image cannot change.
"""

from __future__ import annotations

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.fixedpoint import decode_signed
from gbump.model.spec.fragment import enabled_slots

__all__ = ["tile_cones", "triangle_cones", "cull_lights", "half_intensity_lsb"]

# Float rounding in the bound is covered by this relative margin.
_MARGIN = 1e-9


def half_intensity_lsb(cfg: EngineConfig) -> float:
    """Half an LSB of the diffuse intensity: a B·L below it rounds to a diffuse term of 0."""
    return 2.0 ** -(cfg.intensity_frac_bits + 1)


def tile_cones(normals, tile: int, ignore=None):
    """Per tile of a (H, W, 3) normal map: (cos of the largest tilt, largest length).

    ``normals`` may be floats or decoded codes; a tile that is not full (at the
    map's border) covers what is there. Texels where the (H, W) mask ``ignore``
    is true are left out, as the border's padding is (fragments that sample
    them get no blend, e.g. unperturbed ones under ``skip_unperturbed``): a
    tile with nothing left has cos 1 and length 0, the cone of no normal. A
    zero-length normal counts as tilted all the way (cos -1).
    """
    h, w, _ = normals.shape
    th, tw = -(-h // tile), -(-w // tile)
    length = np.linalg.norm(normals, axis=-1)
    cos = np.where(length > 0, normals[..., 2] / np.where(length > 0, length, 1), -1.0)
    if ignore is not None:
        cos = np.where(ignore, 1.0, cos)
        length = np.where(ignore, 0.0, length)
    pad_h, pad_w = th * tile - h, tw * tile - w
    cos = np.pad(cos, ((0, pad_h), (0, pad_w)), constant_values=1.0)
    length = np.pad(length, ((0, pad_h), (0, pad_w)), constant_values=0.0)
    cos_t = cos.reshape(th, tile, tw, tile).min(axis=(1, 3))
    len_t = length.reshape(th, tile, tw, tile).max(axis=(1, 3))
    return cos_t, len_t


def triangle_cones(tile_cos, tile_len, uv_min, uv_max, map_size, tile: int, reach: int = 4):
    """The cone of each triangle: the worst over the tiles its texel footprint covers.

    ``uv_min``/``uv_max`` (T, 2) are the triangle's UV bounds in texels (already
    scaled by the map's repeat, unwrapped); the footprint is widened by one texel
    for bilinear filtering and wraps around the map. A footprint wider than
    ``reach`` tiles takes the whole map's cone (conservative).
    """
    th, tw = tile_cos.shape
    lo = np.floor((np.asarray(uv_min, dtype=np.float64) - 1.0) / tile).astype(np.int64)
    hi = np.floor((np.asarray(uv_max, dtype=np.float64) + 1.0) / tile).astype(np.int64)
    span = hi - lo
    cos = np.full(len(lo), np.inf)
    length = np.zeros(len(lo))
    # Footprints are mostly a tile or two wide: no pass beyond the widest one.
    reach_u, reach_v = (min(reach, int(span[:, a].max(initial=0)) + 1) for a in (0, 1))
    for du in range(reach_u):
        for dv in range(reach_v):
            inside = (du <= span[:, 0]) & (dv <= span[:, 1])
            u = (lo[:, 0] + du) % tw
            v = (lo[:, 1] + dv) % th
            cos = np.where(inside, np.minimum(cos, tile_cos[v, u]), cos)
            length = np.where(inside, np.maximum(length, tile_len[v, u]), length)
    wide = (span[:, 0] >= reach) | (span[:, 1] >= reach)
    cos[wide] = tile_cos.min()
    length[wide] = tile_len.max()
    return cos, length


def _max_dot(vectors, cos_theta, norm_max, slack):
    """Upper bound of B·V over the cone, per (triangle, light)."""
    length = np.sqrt(vectors[..., 0] ** 2 + vectors[..., 1] ** 2 + vectors[..., 2] ** 2)
    cos_phi = np.clip(np.where(length > 0, vectors[..., 2] / np.where(length > 0, length, 1), 1.0), -1, 1)
    cos_t = np.clip(cos_theta, -1, 1)[:, None]
    # cos(max(phi - theta, 0)) without arccos: 1 inside the cone, else cos(phi - theta)
    # = cos phi cos theta + sin phi sin theta (both angles in [0, pi], sines >= 0).
    apart = cos_phi * cos_t + np.sqrt(1 - cos_phi ** 2) * np.sqrt(1 - cos_t ** 2)
    best = np.where(cos_phi >= cos_t, 1.0, np.minimum(apart, 1.0))
    bound = norm_max[:, None] * length * best + slack * length
    return bound + _MARGIN * (1 + np.abs(bound))


def cull_lights(cfg: EngineConfig, triangles, power_tables, cos_theta, norm_max, slack: float = 0.0):
    """Bump states with the light slots that add exactly nothing disabled.

    Returns the new triangles (the input array is not changed) and the counts of
    what was disabled, ``light_slots_disabled`` and ``triangles_touched``.
    ``slack`` is the largest distance between a normal of the cone and the code
    the fragment stage will see (0 when the cone was measured on codes): a
    number, or a (T, 1) array of one per triangle.
    """
    tri = triangles.copy()
    n = cfg.n_lights
    enabled = enabled_slots(cfg, tri["enable"])
    cos_theta = np.asarray(cos_theta, dtype=np.float64)
    norm_max = np.asarray(norm_max, dtype=np.float64)
    diffuse_zero = ~np.full((len(tri), n), cfg.diffuse_unit)
    if cfg.diffuse_unit:
        no_colour = np.all(tri["diffuse_color"] == 0, axis=-1)
        light = decode_signed(tri["light"], cfg.light_bits)
        rounds_to_zero = _max_dot(light, cos_theta, norm_max, slack) < half_intensity_lsb(cfg)
        diffuse_zero = no_colour | rounds_to_zero
    specular_zero = ~np.full((len(tri), n), cfg.specular_unit)
    if cfg.specular_unit:
        no_colour = np.all(tri["specular_color"] == 0, axis=-1)
        half = decode_signed(tri["half"], cfg.vector_bits)
        last = cfg.power_entries - 1
        top = np.clip(_max_dot(half, cos_theta, norm_max, slack), 0.0, 1.0)
        # One address beyond the rounded bound keeps the test safe at a rounding tie.
        addr = np.minimum(np.floor(top * last + 0.5).astype(np.int64) + 1, last)
        prefix_max = np.maximum.accumulate(np.asarray(power_tables, dtype=np.int64), axis=1)
        reaches_zero_only = prefix_max[tri["power_table"][:, None], addr] == 0
        specular_zero = no_colour | reaches_zero_only
    disable = enabled & diffuse_zero & specular_zero
    bits = (disable.astype(np.int64) << np.arange(n)).sum(axis=1)
    tri["enable"] = tri["enable"] & ~bits.astype(tri["enable"].dtype)
    report = {"light_slots_disabled": int(disable.sum()), "triangles_touched": int(np.count_nonzero(bits))}
    return tri, report
