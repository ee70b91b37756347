"""Martin Newell's Utah teapot (1975): 32 bicubic Bézier patches over 306 control points.

The data set ships as ``model/scene/data/teapot.txt`` in the classic text
form (its header says how to read it).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from gbump.model.scene.builtin import DATA

__all__ = ["teapot_control_points"]


@cache
def teapot_control_points() -> tuple[np.ndarray, np.ndarray]:
    """(32, 16) zero-based control-point indices of each patch (row-major over its 4×4 net)
    and the (306, 3) control points."""
    lines = [line for line in (DATA / "teapot.txt").read_text().splitlines() if line and not line.startswith("#")]
    n_patches = int(lines[0])
    patches = np.array([line.split(",") for line in lines[1:1 + n_patches]], dtype=np.int64) - 1
    n_vertices = int(lines[1 + n_patches])
    vertices = np.array([line.split(",") for line in lines[2 + n_patches:]], dtype=np.float64)
    if patches.shape != (n_patches, 16) or vertices.shape != (n_vertices, 3):
        raise ValueError(f"{DATA / 'teapot.txt'}: expected {n_patches} patches of 16 and {n_vertices} vertices")
    patches.setflags(write=False)
    vertices.setflags(write=False)
    return patches, vertices
