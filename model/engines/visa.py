"""Visa+ (GMD 1996): the interpolated normal plus an aligned perturbation, frame per triangle.

The bump map holds a perturbation ``V = (Δu, Δv)``; an *alignment matrix*
``A`` (3 × 2) takes it into the world, and

    N' = (N + A·V)/|N + A·V|

with ``N`` the interpolated unit normal. Here ``A = [T B]``, the columns of
the triangle's flat bump frame (the Gouraud engine's), and
``(Δu, Δv) = (b_x, b_y)/b_z`` for the map's normal ``b``, so that ``N'``
is Equation 2's normal when the frame is the pixel's. ``A`` is constant
over the triangle: where adjacent triangles' frames differ (the paper names
about 30°) the bumps jump at the shared edge. The lighting is per pixel.
"""

from __future__ import annotations

from gbump.model.engines.attributes import unit, world_lighting
from gbump.model.engines.base import describe
from gbump.model.engines.ops import LOOKUP, NORMALIZE, PIXEL_LIGHT_TERMS, TEXTURE, VIEW_VECTOR, OpCount, Ops, interpolated

__all__ = ["ENGINE", "perturbation"]


def perturbation(bump):
    """``(Δu, Δv)`` (N, 2) of the map's unit normals: ``b = (Δu, Δv, 1)/|…|``."""
    return bump[:, :2] / bump[:, 2:].clip(1e-6)


def shade(attrs):
    t, b, _ = attrs.face_frame
    delta = perturbation(attrs.bump)
    return world_lighting(attrs, unit(attrs.normal + delta[:, :1] * t + delta[:, 1:] * b))


OPS = Ops(
    fragment_terms=(
        ("interpolate N", interpolated(3)),
        ("normalize N", NORMALIZE),
        ("read (Δu, Δv)", LOOKUP),
        ("A·V", OpCount(mul=6)),
        ("normalize N + A·V", NORMALIZE),
        ("view vector", VIEW_VECTOR),
        ("texture", TEXTURE),
    ),
    light_terms=PIXEL_LIGHT_TERMS,
)

ENGINE = describe("visa", OPS, shade)
