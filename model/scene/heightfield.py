"""Height fields over one tile of a bump map, and their normals (Equation 2).

A height field ``h`` is sampled on a ``rows × cols`` grid over the unit tile
(texel centres at ``(j + 0.5)/cols, (i + 0.5)/rows``; row ``i`` runs along v,
column ``j`` along u). Heights are in units of the tile's side, so a
hemisphere of radius 0.1 has height 0.1 at its top and its normals are the
true hemisphere normals. Equation 2 of the paper turns heights into the
normals the bump map stores:

    N = (−h_u, −h_v, 1) / |(−h_u, −h_v, 1)|

with ``h_u, h_v`` central differences that wrap around the tile (maps
repeat). Sign convention: +z leaves the surface, x runs along ``Pu`` and y
along ``Pv``; a raised bump's normals lean away from its centre.
"""

from __future__ import annotations

import numpy as np

from gbump.model.errors import SceneError

__all__ = ["PATTERNS", "height_field", "normals_from_heights", "cylinder_normals"]

PATTERNS = ("flat", "sphere-caps", "bricks", "mexican-hat", "cylinder", "image")


def _tile(rows, cols):
    v, u = np.meshgrid((np.arange(rows) + 0.5) / rows, (np.arange(cols) + 0.5) / cols, indexing="ij")
    return u, v


def sphere_caps(rows, cols, caps=4, radius=0.5, depth=1.0):
    """``caps × caps`` spherical caps per tile; ``radius`` is a fraction of a cell (0.5 = touching)."""
    u, v = _tile(rows, cols)
    cu, cv = (u * caps) % 1.0 - 0.5, (v * caps) % 1.0 - 0.5
    r = radius / caps
    d2 = (cu ** 2 + cv ** 2) / caps ** 2
    return depth * np.sqrt(np.maximum(r * r - d2, 0.0))


def bricks(rows, cols, courses=4, columns=2, mortar=0.1, bevel=0.1, depth=0.05):
    """Running-bond bricks: ``courses`` rows of ``columns`` bricks, every other row shifted by half.

    ``mortar`` and ``bevel`` are fractions of a course's height; a brick's face
    stands ``depth`` above the mortar and falls to it over the bevel.
    """
    u, v = _tile(rows, cols)
    course = np.floor(v * courses)
    fv = v * courses - course
    fu = (u * columns + 0.5 * (course % 2)) % 1.0
    # Distance from the brick's edge in units of a course's height.
    aspect = courses / columns
    edge = np.minimum(np.minimum(fv, 1.0 - fv), np.minimum(fu, 1.0 - fu) * aspect)
    face = np.clip((edge - mortar / 2) / bevel, 0.0, 1.0) if bevel > 0 else (edge > mortar / 2) * 1.0
    return depth * face


def mexican_hat(rows, cols, sigma=0.15, depth=0.1):
    """The Ricker wavelet ``(1 - r²/σ²)·exp(-r²/2σ²)`` centred on the tile."""
    u, v = _tile(rows, cols)
    r2 = ((u - 0.5) ** 2 + (v - 0.5) ** 2) / sigma ** 2
    return depth * (1.0 - r2) * np.exp(-r2 / 2)


def cylinder_normals(rows, cols, angle_deg=30.0):
    """The surface normal of a cylinder facet baked into the map (Figures 5B, 8).

    One tile spans one flat facet that covers ``angle_deg`` of the cylinder;
    across it the true surface normal turns from ``-angle/2`` to ``+angle/2``
    about the v axis. Computed in closed form (the profile is a circular arc
    whose slope at u is ``tan`` of the turn), so the map holds exactly the
    normals of the smooth cylinder.
    """
    u, _ = _tile(rows, cols)
    phi = np.radians(angle_deg) * (u - 0.5)
    return np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], -1)


def normals_from_heights(heights):
    """Equation 2 on a periodic height field (rows, cols) → unit normals (rows, cols, 3)."""
    h = np.asarray(heights, dtype=np.float64)
    rows, cols = h.shape
    hu = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) * (cols / 2.0)
    hv = (np.roll(h, -1, axis=0) - np.roll(h, 1, axis=0)) * (rows / 2.0)
    n = np.stack([-hu, -hv, np.ones_like(h)], -1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def height_field(pattern: str, rows: int, cols: int, params: dict, where: str = "bump"):
    """Heights of a named pattern (not ``cylinder`` or ``image``, which are handled by the caller)."""
    makers = {
        "flat": lambda: np.zeros((rows, cols)),
        "sphere-caps": lambda: sphere_caps(rows, cols, **params),
        "bricks": lambda: bricks(rows, cols, **params),
        "mexican-hat": lambda: mexican_hat(rows, cols, **params),
    }
    if pattern not in makers:
        raise SceneError(f"{where}: pattern '{pattern}' has no height field")
    return makers[pattern]()
