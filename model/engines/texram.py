"""TexRam (Tübingen): an orthonormal frame per pixel from the normal and a main direction.

Per fragment the interpolated normal ``N`` and an interpolated *main
direction* ``m`` (here the surface's u direction ``Pu`` at the vertices)
make the frame

    e1 = (m × N)/|m × N|,   e2 = N × e1,   N' = b_x·e2 − b_y·e1 + b_z·N

for the bump map's unit normal ``b``: with ``m`` along ``Pu``, ``e2`` is
``Pu`` made perpendicular to ``N`` and ``−e1 = N × e2`` runs along v. The
frame is orthonormal, so ``N'`` needs no normalization; the price is two
unit vectors per pixel (extra hardware), the gain fewer discontinuities at
triangle edges than a per-triangle frame. The frame cannot tell a mirrored
parametrization (its v axis is always ``N × e2``). L and H are per pixel.
"""

from __future__ import annotations

import numpy as np

from gbump.model.engines.attributes import unit_or, world_lighting
from gbump.model.engines.base import describe
from gbump.model.engines.ops import CROSS, LOOKUP, NORMALIZE, PIXEL_LIGHT_TERMS, TEXTURE, VIEW_VECTOR, OpCount, Ops, interpolated


def shade(attrs):
    n = attrs.normal
    _, bitangent, _ = attrs.face_frame
    m = attrs.interpolate(attrs.vertex_derivatives[0])
    e1 = unit_or(np.cross(m, n), -bitangent)
    e2 = np.cross(n, e1)
    b = attrs.bump
    perturbed = b[:, :1] * e2 - b[:, 1:2] * e1 + b[:, 2:] * n
    return world_lighting(attrs, perturbed)


OPS = Ops(
    fragment_terms=(
        ("interpolate N, m", interpolated(6)),
        ("normalize N", NORMALIZE),
        ("m × N", CROSS),
        ("normalize e1", NORMALIZE),
        ("e2 = N × e1", CROSS),
        ("read b", LOOKUP),
        ("b_x e2 − b_y e1 + b_z N", OpCount(mul=9)),
        ("view vector", VIEW_VECTOR),
        ("texture", TEXTURE),
    ),
    light_terms=PIXEL_LIGHT_TERMS,
)

ENGINE = describe("texram", OPS, shade)
