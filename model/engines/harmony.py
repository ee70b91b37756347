"""Harmony (Evans & Sutherland): interpolated coordinate systems.

Per vertex the three vectors of Blinn's perturbation, ``a = Pv × N``,
``b = N × Pu`` and ``c = N`` (what ``Pu × Pv`` is on a smooth surface), with
unit ``Pu``, ``Pv``, are interpolated across the triangle, and the map's
normal ``n`` is taken into the world by them:

    N' = (n_x·a + n_y·b + n_z·c)/|…|

which is Blinn's ``N + D`` up to the factor ``n_z``, without the per-pixel
cross products. Each light's direction L and half vector H are formed per
vertex (H with the vertex's view vector), interpolated and normalized per
fragment: an interpolated light direction per light. The lighting is per
pixel in world space.
"""

from __future__ import annotations

import numpy as np

from gbump.model.engines.attributes import unit, accumulate
from gbump.model.engines.base import describe
from gbump.model.engines.ops import BLEND, DOT, LOOKUP, NORMALIZE, POWER, TEXTURE, OpCount, Ops, interpolated


def shade(attrs):
    pu, pv = attrs.vertex_derivatives
    normals = attrs.frame.prepared.geometry.normals
    a = attrs.interpolate(np.cross(pv, normals))
    b = attrs.interpolate(np.cross(normals, pu))
    c = attrs.interpolate(normals)
    n = attrs.bump
    perturbed = unit(n[:, :1] * a + n[:, 1:2] * b + n[:, 2:] * c)
    lights, halves = [], []
    for l_vec in attrs.light_direction:
        lights.append(unit(attrs.interpolate(np.broadcast_to(l_vec, normals.shape))))
        halves.append(unit(attrs.interpolate(unit(l_vec + attrs.vertex_view))))
    return accumulate(attrs, perturbed, lights, halves)


OPS = Ops(
    fragment_terms=(
        ("interpolate Pv × N, N × Pu, N", interpolated(9)),
        ("read n", LOOKUP),
        ("n_x a + n_y b + n_z c", OpCount(mul=9)),
        ("normalize N'", NORMALIZE),
        ("texture", TEXTURE),
    ),
    light_terms=(
        ("interpolate L, H", interpolated(6)),
        ("normalize L, H", NORMALIZE * 2),
        ("N'·L, N'·H", DOT * 2),
        ("power", POWER),
        ("blend", BLEND),
    ),
)

ENGINE = describe("harmony", OPS, shade)
