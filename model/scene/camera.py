"""View and projection (OpenGL conventions) and the viewer direction for lighting.

Eye space looks down −z; clip space is OpenGL's (−w ≤ x, y, z ≤ w inside),
window space has y downwards (row 0 at the top) and depth (z_ndc + 1)/2.

The parallel-viewer assumption (section 5.4, simplification 2): the view
vector V is constant over a triangle. Orthographic cameras have one V for
the whole frame, the camera's backward axis. Perspective cameras take V
per triangle, from the triangle's centroid to the eye, so the half vector
``H = (L + V)/|L + V|`` of each bump light is constant over the triangle, as
the bump state requires. The Gouraud colour (OpenGL lighting per vertex)
and the ``ideal`` rendering (per pixel) use the local viewer instead.
"""

from __future__ import annotations

import math

import numpy as np

from gbump.model.values import holder
from gbump.model.scene.description import Camera

__all__ = ["View", "make_view"]


@holder(frozen=True)
class View:
    """The camera's view of a ``width`` × ``height`` frame: its view and projection matrices."""

    camera: Camera
    width: int
    height: int
    view: np.ndarray        # world → eye, 4×4
    projection: np.ndarray  # eye → clip, 4×4

    @property
    def eye(self) -> np.ndarray:
        return np.asarray(self.camera.position, dtype=np.float64)

    @property
    def backward(self) -> np.ndarray:
        """Unit vector from the target towards the camera (the orthographic view vector)."""
        return self.view[2, :3].copy()

    @property
    def orthographic(self) -> bool:
        return self.camera.projection == "orthographic"

    def to_clip(self, points) -> np.ndarray:
        """World points (N, 3) → clip coordinates (N, 4)."""
        m = self.projection @ self.view
        return points @ m[:, :3].T + m[:, 3]

    def view_vectors(self, points) -> np.ndarray:
        """Unit vectors from ``points`` (N, 3) towards the viewer (constant if orthographic)."""
        if self.orthographic:
            return np.broadcast_to(self.backward, np.shape(points)).copy()
        v = self.eye - points
        return v / np.linalg.norm(v, axis=1, keepdims=True)


def make_view(camera: Camera, width: int, height: int) -> View:
    eye = np.asarray(camera.position, dtype=np.float64)
    forward = np.asarray(camera.target, dtype=np.float64) - eye
    forward /= np.linalg.norm(forward)
    side = np.cross(forward, camera.up)
    side /= np.linalg.norm(side)
    up = np.cross(side, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = side, up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    aspect = width / height
    n, f = camera.near, camera.far
    proj = np.zeros((4, 4))
    if camera.projection == "orthographic":
        top = camera.height / 2
        proj[0, 0], proj[1, 1] = 1 / (top * aspect), 1 / top
        proj[2, 2], proj[2, 3] = -2 / (f - n), -(f + n) / (f - n)
        proj[3, 3] = 1.0
    else:
        t = 1 / math.tan(math.radians(camera.fov) / 2)
        proj[0, 0], proj[1, 1] = t / aspect, t
        proj[2, 2], proj[2, 3] = -(f + n) / (f - n), -2 * f * n / (f - n)
        proj[3, 2] = -1.0
    return View(camera, width, height, view, proj)
