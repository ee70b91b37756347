"""Triangle meshes with vertex normals and UVs, and the built-in surfaces.

Every generator returns a :class:`Mesh` whose triangles wind counter-clockwise
seen from outside (``(P1-P0)×(P2-P0)`` points out), whose UVs run over
[0, 1]² once and whose parametrization has ``Pu × Pv`` along the outward
normal, so that the bump frame of section 5.4.3 has ``u`` along ``Pu`` and
``v`` along ``Pv``. Surfaces are tessellated as grids over (u, v): the paper's
"square patched" models (sphere, torus, cylinder, rectangle) and the
teapot's Bézier patches.
"""

from __future__ import annotations

import numpy as np

from gbump.model.values import holder
from gbump.model.errors import SceneError

POSITION_LIMIT = 1e6

__all__ = ["Mesh", "sphere", "torus", "cylinder", "rectangle", "teapot", "grid_triangles", "smooth_normals"]


@holder
class Mesh:
    """An indexed triangle mesh.

    Attributes
    ----------
    positions : float64 (V, 3)
    normals : float64 (V, 3), unit vectors
    uvs : float64 (V, 2)
    triangles : int64 (T, 3), indices into the vertex arrays
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    triangles: np.ndarray

    def check(self, where: str) -> "Mesh":
        """Reject NaN/infinite values, bad shapes and out-of-range indices, naming ``where``."""
        v = len(self.positions)
        shapes = {"positions": (v, 3), "normals": (v, 3), "uvs": (v, 2)}
        for name, shape in shapes.items():
            array = getattr(self, name)
            if array.shape != shape:
                raise SceneError(f"{where}: mesh {name} have shape {array.shape}, expected {shape}")
            if not np.all(np.isfinite(array)):
                raise SceneError(f"{where}: mesh {name} hold NaN or infinite values")
        if len(self.positions) and np.abs(self.positions).max() > POSITION_LIMIT:
            raise SceneError(f"{where}: mesh positions must lie within ±{POSITION_LIMIT:g} "
                             f"(after the object's transform), not {np.abs(self.positions).max():g}")
        tri = self.triangles
        if tri.ndim != 2 or tri.shape[1] != 3:
            raise SceneError(f"{where}: mesh triangles have shape {tri.shape}, expected (T, 3)")
        if len(tri) and (tri.min() < 0 or tri.max() >= v):
            raise SceneError(f"{where}: a mesh triangle names a vertex that does not exist")
        return self

    def transformed(self, matrix: np.ndarray) -> "Mesh":
        """The mesh under an affine 4×4 ``matrix`` (normals by the inverse transpose)."""
        linear = matrix[:3, :3]
        positions = self.positions @ linear.T + matrix[:3, 3]
        normals = self.normals @ np.linalg.inv(linear)
        normals = _unit(normals)
        triangles = self.triangles
        if np.linalg.det(linear) < 0:
            # A mirroring transform flips the winding; restore counter-clockwise from outside.
            triangles = triangles[:, [0, 2, 1]]
        return Mesh(positions, normals, self.uvs, triangles)


def _unit(v):
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(norm > 0, norm, 1.0)


def grid_triangles(nu: int, nv: int, offset: int = 0) -> np.ndarray:
    """Two counter-clockwise triangles per cell of a (nu+1)×(nv+1) vertex grid, index = i*(nv+1)+j."""
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (i * (nv + 1) + j).ravel() + offset
    b = a + nv + 1
    return np.stack([np.stack([a, b, b + 1], 1), np.stack([a, b + 1, a + 1], 1)], 1).reshape(-1, 3)


def _grid(nu, nv):
    u, v = np.meshgrid(np.linspace(0.0, 1.0, nu + 1), np.linspace(0.0, 1.0, nv + 1), indexing="ij")
    return u.ravel(), v.ravel()


def _segments(nu, nv, where, minimum=(1, 1)):
    for n, lo, name in ((nu, minimum[0], "u"), (nv, minimum[1], "v")):
        if isinstance(n, bool) or not isinstance(n, int) or not lo <= n <= 4096:
            raise SceneError(f"{where}: the count along {name} must be an integer between {lo} and 4096, not {n!r}")


def sphere(radius=1.0, nu=32, nv=16, where="sphere") -> Mesh:
    """Longitude u (from +x towards +y), latitude v (south pole to north pole)."""
    _segments(nu, nv, where, (3, 2))
    u, v = _grid(nu, nv)
    theta, phi = 2 * np.pi * u, np.pi * (v - 0.5)
    n = np.stack([np.cos(phi) * np.cos(theta), np.cos(phi) * np.sin(theta), np.sin(phi)], 1)
    return Mesh(radius * n, n, np.stack([u, v], 1), grid_triangles(nu, nv))


def torus(major=1.0, minor=0.4, nu=64, nv=32, where="torus") -> Mesh:
    """u around the axis (z), v around the tube, starting at the outer equator."""
    _segments(nu, nv, where, (3, 3))
    u, v = _grid(nu, nv)
    a, b = 2 * np.pi * u, 2 * np.pi * v
    n = np.stack([np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)], 1)
    centre = np.stack([major * np.cos(a), major * np.sin(a), np.zeros_like(a)], 1)
    return Mesh(centre + minor * n, n, np.stack([u, v], 1), grid_triangles(nu, nv))


def cylinder(radius=1.0, height=2.0, nu=32, nv=1, where="cylinder") -> Mesh:
    """An open tube around z, centred on the origin: u around, v up."""
    _segments(nu, nv, where, (3, 1))
    u, v = _grid(nu, nv)
    a = 2 * np.pi * u
    n = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], 1)
    p = radius * n + np.stack([np.zeros_like(v), np.zeros_like(v), height * (v - 0.5)], 1)
    return Mesh(p, n, np.stack([u, v], 1), grid_triangles(nu, nv))


def rectangle(width=2.0, height=2.0, nu=1, nv=1, where="rectangle") -> Mesh:
    """The rectangle in the z = 0 plane facing +z, centred on the origin, u along x, v along y."""
    _segments(nu, nv, where)
    u, v = _grid(nu, nv)
    p = np.stack([width * (u - 0.5), height * (v - 0.5), np.zeros_like(u)], 1)
    n = np.tile([0.0, 0.0, 1.0], (len(u), 1))
    return Mesh(p, n, np.stack([u, v], 1), grid_triangles(nu, nv))


def _bernstein(t):
    s = 1.0 - t
    return np.stack([s ** 3, 3 * t * s ** 2, 3 * t ** 2 * s, t ** 3], -1)


def _bernstein_derivative(t):
    s = 1.0 - t
    return np.stack([-3 * s ** 2, 3 * s ** 2 - 6 * t * s, 6 * t * s - 3 * t ** 2, 3 * t ** 2], -1)


def teapot(density=8, where="teapot") -> Mesh:
    """The 32 Newell patches, each a (density+1)² grid; each patch gets UVs over [0, 1]².

    u runs along a patch row (around the teapot), v along its columns
    (downwards on the body); collapsed patch edges (lid and bottom centres)
    give zero-area triangles, which the geometry stage counts and skips.
    """
    _segments(density, density, where)
    from gbump.model.scene.teapot import teapot_control_points   # here: a scene without a teapot loads no patches

    patches, vertices = teapot_control_points()
    control = vertices[patches].reshape(-1, 4, 4, 3)
    u, v = _grid(density, density)
    bu, bv = _bernstein(u), _bernstein(v)
    points = np.einsum("ni,nj,pjic->pnc", bu, bv, control)
    normals = _patch_normals(control, u, v)
    count = len(control) * len(u)
    triangles = np.concatenate([grid_triangles(density, density, k * len(u)) for k in range(len(control))])
    uvs = np.tile(np.stack([u, v], 1), (len(control), 1))
    return Mesh(points.reshape(count, 3), normals.reshape(count, 3), uvs, triangles)


def _patch_normals(control, u, v):
    # The control net's row index j goes with v, the column index i with u; S_u × S_v points out.
    def at(uu, vv):
        du = np.einsum("ni,nj,pjic->pnc", _bernstein_derivative(uu), _bernstein(vv), control)
        dv = np.einsum("ni,nj,pjic->pnc", _bernstein(uu), _bernstein_derivative(vv), control)
        return np.cross(du, dv)

    normals = at(u, v)
    norm = np.linalg.norm(normals, axis=-1)
    # At a collapsed edge one derivative vanishes: take the normal a little inside the patch.
    eps = 1e-4
    inside = at(np.clip(u, eps, 1 - eps), np.clip(v, eps, 1 - eps))
    normals = np.where((norm < 1e-9)[..., None], inside, normals)
    return _unit(normals)


def smooth_normals(positions, triangles) -> np.ndarray:
    """Area-weighted vertex normals of a mesh that has none (vertices no triangle uses get +z)."""
    p = positions[triangles]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    normals = np.zeros_like(positions)
    for corner in range(3):
        np.add.at(normals, triangles[:, corner], face)
    norm = np.linalg.norm(normals, axis=1)
    normals[norm == 0] = (0.0, 0.0, 1.0)
    return _unit(normals)
