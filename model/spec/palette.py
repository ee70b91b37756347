"""Palettised bump normals: up to 256 orientations addressed by an 8-bit index.

``build_palette`` clusters a normal map into ``2**palette_index_bits``
orientations (spherical k-means on the distinct normals, weighted by how often
each occurs), quantizes them to the configuration's normal format and encodes
the map as indices. The palette is what a driver loads into the RTL's palette
memory; the angular error it adds is reported, not hidden.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.interrupt import at_once
from gbump.model.progress import shown
from gbump.model.spec.fixedpoint import signed_code

__all__ = ["Palette", "build_palette", "encode_normals"]

_UNPERTURBED = np.array([0.0, 0.0, 1.0])


@dataclass
class Palette:
    """A bump palette and the index map of the normal map it was built from.

    Attributes
    ----------
    normals : float64 (P, 3)
        The palette's unit orientations (what the ``float`` rendering uses).
    codes : int64 (P, 3)
        Their signed ``normal_bits`` codes (what the RTL's palette memory holds).
    indices : uint8/uint16 array of the map's shape without its last axis
    mean_error_deg, max_error_deg : float
        Angle between each map normal and its palette orientation.
    """

    normals: np.ndarray
    codes: np.ndarray
    indices: np.ndarray
    mean_error_deg: float
    max_error_deg: float


def encode_normals(palette_normals, normals, chunk: int = 1 << 14):
    """Index of the nearest palette orientation (largest dot product) of each normal."""
    flat = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    centres = np.asarray(palette_normals, dtype=np.float64).T
    out = np.empty(len(flat), dtype=np.int64)
    for start in range(0, len(flat), chunk):
        out[start:start + chunk] = np.argmax(flat[start:start + chunk] @ centres, axis=1)
    return out.reshape(np.shape(normals)[:-1])


@at_once
@shown("palette build")
def build_palette(cfg: EngineConfig, normal_map, iterations: int = 24, seed: int = 1) -> Palette:
    """Cluster ``normal_map`` (…, 3, unit vectors) into ``cfg.palette_entries`` orientations."""
    flat = np.asarray(normal_map, dtype=np.float64).reshape(-1, 3)
    if len(flat) == 0 or not np.all(np.isfinite(flat)):
        raise GbumpError("normal map for the palette is empty or holds NaN/infinite values")
    flat = flat / np.linalg.norm(flat, axis=1, keepdims=True)
    distinct, weights = np.unique(np.round(flat, 9), axis=0, return_counts=True)
    distinct = distinct / np.linalg.norm(distinct, axis=1, keepdims=True)
    size = cfg.palette_entries
    keep_flat = bool(np.any(distinct @ _UNPERTURBED > 1 - 1e-12))
    if len(distinct) <= size:
        centres = distinct
    else:
        centres = _spherical_kmeans(distinct, weights.astype(np.float64), size, keep_flat, iterations, seed)
    if keep_flat:
        # The unperturbed normal must be exact: the skip of section 5.4.2 recognises its code.
        others = centres[centres @ _UNPERTURBED < 1 - 1e-12]
        centres = np.vstack([_UNPERTURBED, others])[:size]
    padded = np.vstack([centres, np.repeat(centres[:1], size - len(centres), axis=0)])
    index = encode_normals(padded, flat)
    cos = np.clip(np.einsum("ij,ij->i", flat, padded[index]), -1.0, 1.0)
    angles = np.degrees(np.arccos(cos))
    dtype = np.uint8 if size <= 256 else np.uint16
    return Palette(
        normals=padded,
        codes=signed_code(padded, cfg.normal_bits),
        indices=index.astype(dtype).reshape(np.shape(normal_map)[:-1]),
        mean_error_deg=float(angles.mean()),
        max_error_deg=float(angles.max()),
    )


_CLUSTER_POINTS = 1 << 14  # k-means runs on at most this many distinct normals


def _spherical_kmeans(points, weights, k, keep_flat, iterations, seed):
    rng = np.random.default_rng(seed)
    if len(points) > _CLUSTER_POINTS:
        # A weighted sample is enough to place the centres; every normal of the
        # map is still encoded against them exactly (``encode_normals``).
        pick = rng.choice(len(points), _CLUSTER_POINTS, replace=False, p=weights / weights.sum())
        points, weights = points[pick], weights[pick]
    centres = _kmeans_pp(points, weights, k, keep_flat, rng)
    previous = None
    for _ in range(iterations):
        label = encode_normals(centres, points)
        if previous is not None and np.array_equal(label, previous):
            break
        previous = label
        sums = np.zeros_like(centres)
        np.add.at(sums, label, points * weights[:, None])
        norms = np.linalg.norm(sums, axis=1)
        empty = norms == 0
        sums[~empty] /= norms[~empty, None]
        sums[empty] = centres[empty]
        if keep_flat:
            sums[0] = _UNPERTURBED
        centres = sums
    return centres


def _kmeans_pp(points, weights, k, keep_flat, rng):
    """k-means++ seeding on the sphere (distance 1 - cos), weighted by occurrence."""
    first = _UNPERTURBED if keep_flat else points[rng.choice(len(points), p=weights / weights.sum())]
    centres = [first]
    gap = np.maximum(1.0 - points @ first, 0.0)
    for _ in range(1, k):
        p = gap * weights
        if p.sum() <= 0:
            break
        c = points[rng.choice(len(points), p=p / p.sum())]
        centres.append(c)
        gap = np.minimum(gap, np.maximum(1.0 - points @ c, 0.0))
    while len(centres) < k:
        centres.append(centres[0])
    return np.array(centres)
