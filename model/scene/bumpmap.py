"""Bump maps and textures: maps over (u, v), repeated, sampled nearest or bilinear.

A map's row 0 lies at v = 0 (images read from files are flipped, so that an
image's top row lies at v = 1 as in OpenGL). ``repeat`` tiles the map over
the surface: the texel coordinate is ``(u·ru, v·rv)`` wrapped into [0, 1).
Bilinear filtering of bump vectors (Figure 5A) blends the four nearest
normals and renormalizes the result.
"""

from __future__ import annotations

import numpy as np

from gbump.model.values import holder
from gbump.model.errors import SceneError
from gbump.model.scene.heightfield import cylinder_normals, height_field, normals_from_heights
from gbump.model.image_io import read_image
from gbump.model.interrupt import at_once
from gbump.model.progress import shown
from gbump.model.limits import check_map

__all__ = ["Map2D", "BumpMap", "FILTERS", "make_bump_map", "make_texture"]

FILTERS = ("nearest", "bilinear")


@holder
class Map2D:
    """Values (rows, cols, channels) over the unit tile, repeated ``repeat`` times over [0, 1]²."""

    values: np.ndarray
    repeat: tuple[float, float] = (1.0, 1.0)
    filter: str = "nearest"

    def _coords(self, uv):
        rows, cols = self.values.shape[:2]
        s = uv[:, 0] * self.repeat[0]
        t = uv[:, 1] * self.repeat[1]
        return (s - np.floor(s)) * cols, (t - np.floor(t)) * rows

    def nearest_index(self, uv) -> np.ndarray:
        """Flat index (row·cols + col) of the texel under each (u, v)."""
        rows, cols = self.values.shape[:2]
        x, y = self._coords(uv)
        col = np.minimum(x.astype(np.int64), cols - 1)
        row = np.minimum(y.astype(np.int64), rows - 1)
        return row * cols + col

    def sample(self, uv) -> np.ndarray:
        """Values (N, channels) at ``uv`` (N, 2) with this map's filter."""
        flat = self.values.reshape(-1, self.values.shape[2])
        if self.filter == "nearest":
            return flat[self.nearest_index(uv)]
        rows, cols = self.values.shape[:2]
        x, y = self._coords(uv)
        x, y = x - 0.5, y - 0.5
        x0, y0 = np.floor(x), np.floor(y)
        fx, fy = (x - x0)[:, None], (y - y0)[:, None]
        c0 = x0.astype(np.int64) % cols
        r0 = y0.astype(np.int64) % rows
        c1, r1 = (c0 + 1) % cols, (r0 + 1) % rows
        top = flat[r0 * cols + c0] * (1 - fx) + flat[r0 * cols + c1] * fx
        bottom = flat[r1 * cols + c0] * (1 - fx) + flat[r1 * cols + c1] * fx
        return top * (1 - fy) + bottom * fy


class BumpMap(Map2D):
    """A map of unit bump normals; bilinear samples are renormalized."""

    def sample(self, uv) -> np.ndarray:
        n = super().sample(uv)
        if self.filter == "bilinear":
            n = n / np.linalg.norm(n, axis=1, keepdims=True)
        return n


@at_once
@shown("bump map")
def make_bump_map(spec, base_dir, where) -> BumpMap:
    """The bump map of a scene's ``bump`` table (a :class:`~gbump.model.scene.description.BumpSpec`)."""
    if spec.pattern == "image":
        image = read_image(base_dir / spec.file, f"{where}.file", spec.size,
                           lambda cols, rows: check_map(cols, rows, f"{where}.file"))
        _in_unit_range(image, f"{where}.file", spec.file)
        heights = image[::-1, :, :3].mean(axis=2) * spec.params.get("depth", 1.0)
        return _bump_map(normals_from_heights(heights), spec)
    cols, rows = spec.size
    if spec.pattern == "cylinder":
        normals = cylinder_normals(rows, cols, **spec.params)
    else:
        normals = normals_from_heights(height_field(spec.pattern, rows, cols, spec.params, where))
    return _bump_map(normals, spec)


def _bump_map(normals, spec) -> BumpMap:
    flat = (normals[..., 0] == 0) & (normals[..., 1] == 0)
    normals[flat] = (0.0, 0.0, 1.0)  # also turns -0.0 into 0.0
    return BumpMap(normals, spec.repeat, spec.filter)


def _in_unit_range(values, where, name) -> None:
    """Image values are refused outside [0, 1], for heights as for textures: nothing is clamped."""
    if values.min() < 0 or values.max() > 1:
        raise SceneError(f"{where}: image '{name}' has values outside [0, 1] "
                         f"(from {values.min():.6g} to {values.max():.6g})")


def make_texture(material, base_dir, where) -> Map2D | None:
    """The material's texture: an image file, the built-in ``checker``, or None (white)."""
    if material.texture is None:
        return None
    if material.texture == "checker":
        n = material.checks
        v, u = np.meshgrid(np.arange(2 * n), np.arange(2 * n), indexing="ij")
        black = ((u + v) % 2 == 1)[..., None]
        values = np.where(black, 0.0, 1.0) * np.ones(3)
    else:
        image = read_image(base_dir / material.texture, f"{where}.texture")
        values = image[::-1]
        if values.shape[2] == 1:
            values = np.repeat(values, 3, axis=2)
        values = values[:, :, :3]
        _in_unit_range(values, f"{where}.texture", material.texture)
    return Map2D(np.ascontiguousarray(values), material.texture_repeat, material.texture_filter)
