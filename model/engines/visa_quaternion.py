"""Visa+ with quaternions: the alignment frame interpolated as a rotation.

Each vertex's orthonormal tangent frame ``(T, B, N)`` becomes a unit
quaternion; per fragment the three quaternions are blended with the
barycentric weights (after choosing each one's sign to lie in the first
one's hemisphere, as ``q`` and ``−q`` are the same rotation) and
normalized, and the rotation ``R(q)`` gives the whole frame:

    N' = R(q)·(Δu, Δv, 1) / |…|

so the perturbation axes turn smoothly across edges, and the normal is the
frame's own third axis. A mirrored frame (``B = −N × T``) is a reflection,
not a rotation: its v perturbation changes sign instead. The lighting is
per pixel.
"""

from __future__ import annotations

import numpy as np

from gbump.model.engines.attributes import dot, unit, world_lighting
from gbump.model.engines.base import describe
from gbump.model.engines.ops import LOOKUP, NORMALIZE, PIXEL_LIGHT_TERMS, TEXTURE, VIEW_VECTOR, OpCount, Ops, interpolated
from gbump.model.engines.visa import perturbation

__all__ = ["ENGINE", "frame_quaternions", "quaternion_axes"]


def frame_quaternions(t, b, n):
    """Unit quaternions (M, 4) ``(w, x, y, z)`` of the rotations whose matrix columns are ``t, b, n``.

    The frames must be orthonormal and right-handed. The largest of the
    four candidate components is taken from the diagonal, so no division
    is by a small number.
    """
    m = np.stack([t, b, n], axis=-1)  # (M, 3, 3), columns t, b, n
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    candidates = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], 1)
    pick = np.argmax(candidates, axis=1)
    s = 2.0 * np.sqrt(np.maximum(candidates[np.arange(len(m)), pick], 1e-300))
    q = np.empty((len(m), 4))
    sub = {
        0: lambda: (s / 4, (m[:, 2, 1] - m[:, 1, 2]) / s, (m[:, 0, 2] - m[:, 2, 0]) / s, (m[:, 1, 0] - m[:, 0, 1]) / s),
        1: lambda: ((m[:, 2, 1] - m[:, 1, 2]) / s, s / 4, (m[:, 0, 1] + m[:, 1, 0]) / s, (m[:, 0, 2] + m[:, 2, 0]) / s),
        2: lambda: ((m[:, 0, 2] - m[:, 2, 0]) / s, (m[:, 0, 1] + m[:, 1, 0]) / s, s / 4, (m[:, 1, 2] + m[:, 2, 1]) / s),
        3: lambda: ((m[:, 1, 0] - m[:, 0, 1]) / s, (m[:, 0, 2] + m[:, 2, 0]) / s, (m[:, 1, 2] + m[:, 2, 1]) / s, s / 4),
    }
    for case, formula in sub.items():
        rows = pick == case
        q[rows] = np.stack(formula(), 1)[rows]
    return q


def quaternion_axes(q):
    """The columns (each (M, 3)) of the rotation matrix of unit quaternions ``q`` (M, 4)."""
    w, x, y, z = q.T
    c0 = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], 1)
    c1 = np.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], 1)
    c2 = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], 1)
    return c0, c1, c2


def _vertex_rotations(attrs):
    """Per vertex: the quaternion of the right-handed frame (T, N × T, N) and the sign of B."""
    t, b, n = attrs.vertex_frame
    right = np.cross(n, t)
    return frame_quaternions(t, right, n), np.where(dot(b, right) < 0, -1.0, 1.0)


def shade(attrs):
    q_vertex, handedness = _vertex_rotations(attrs)
    q = q_vertex[attrs.corners]                        # (N, 3 corners, 4)
    sign = np.where(np.einsum("nkc,nc->nk", q, q[:, 0]) < 0, -1.0, 1.0)
    q = unit(np.einsum("nk,nkc->nc", attrs.weights * sign, q))
    c0, c1, c2 = quaternion_axes(q)
    delta = perturbation(attrs.bump)
    flip = attrs.interpolate(handedness)
    normal = unit(delta[:, :1] * c0 + (delta[:, 1] * np.where(flip < 0, -1.0, 1.0))[:, None] * c1 + c2)
    return world_lighting(attrs, normal)


OPS = Ops(
    fragment_terms=(
        ("interpolate q", interpolated(4)),
        ("normalize q", OpCount(mul=8, div=1, sqrt=1)),
        ("rotation matrix from q", OpCount(mul=10)),
        ("read (Δu, Δv)", LOOKUP),
        ("R·(Δu, Δv, 1)", OpCount(mul=6)),
        ("normalize N'", NORMALIZE),
        ("view vector", VIEW_VECTOR),
        ("texture", TEXTURE),
    ),
    light_terms=PIXEL_LIGHT_TERMS,
)

ENGINE = describe("visa-quaternion", OPS, shade)
