"""Blinn 1978: the classic per-pixel perturbation of the interpolated normal.

Per fragment, with the interpolated unit normal ``N`` and the interpolated
surface derivatives ``Pu``, ``Pv`` (unit length, see ``attributes``), the
height field's slopes ``F_u``, ``F_v`` (read from the bump map) move the
normal by

    D = F_u·(N × Pv) + F_v·(Pu × N),      N' = (N + D)/|N + D|

(``|N| = 1``). For orthonormal ``Pu``, ``Pv`` this is Equation 1 with k = 1,
the ``ideal`` rendering's normal; where the parametrization is skewed
(``Pu`` not perpendicular to ``Pv``, as on the teapot's patches) the bump
leans along the true derivatives. L (distant) and H (local viewer) are
formed per pixel: everything is per-pixel geometry, the paper's quality
reference.
"""

from __future__ import annotations

import numpy as np

from gbump.model.engines.attributes import unit, unit_or, world_lighting
from gbump.model.engines.base import describe, slopes
from gbump.model.engines.ops import CROSS, LOOKUP, NORMALIZE, PIXEL_LIGHT_TERMS, TEXTURE, VIEW_VECTOR, OpCount, Ops, interpolated


def shade(attrs):
    n = attrs.normal
    pu_vertex, pv_vertex = attrs.vertex_derivatives
    t, b, _ = attrs.face_frame
    pu = unit_or(attrs.interpolate(pu_vertex), t)
    pv = unit_or(attrs.interpolate(pv_vertex), b)
    fu, fv = slopes(attrs.bump)
    d = fu[:, None] * np.cross(n, pv) + fv[:, None] * np.cross(pu, n)
    return world_lighting(attrs, unit(n + d))


OPS = Ops(
    fragment_terms=(
        ("interpolate N, Pu, Pv", interpolated(9)),
        ("normalize N, Pu, Pv", NORMALIZE * 3),
        ("read F_u, F_v", LOOKUP),
        ("N × Pv, Pu × N", CROSS * 2),
        ("F_u·(N × Pv) + F_v·(Pu × N)", OpCount(mul=6)),
        ("normalize N + D", NORMALIZE),
        ("view vector", VIEW_VECTOR),
        ("texture", TEXTURE),
    ),
    light_terms=PIXEL_LIGHT_TERMS,
)

ENGINE = describe("blinn", OPS, shade)
