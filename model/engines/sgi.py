"""SGI (Peercy, Airey and Cabral 1997): a tangent-space normal map, L and H per vertex.

The geometry stage takes each bump light's L and the half vector H into
every vertex's tangent space (the orthonormal frame of the vertex normal
and its u tangent) — H from the vertex's own view vector — and the
rasterizer interpolates them. Per fragment and light both are normalized
and dotted with the map's normal, which is used as it is stored:

    fd = max(b·L̂, 0),   fs = max(b·Ĥ, 0)^s,   L̂ = L/|L|, Ĥ = H/|H|

The cost sits in the geometry engine (two vectors per light per vertex)
and in six interpolated components per light; the map belongs to the
surface's tangent space. The Gouraud engine's interpolated-vector option
(``half_vector``/``light_vector = "interpolated"``) is this scheme without
the normalization. The other lights come from the Gouraud colour: there is
no world-space normal per pixel.
"""

from __future__ import annotations

import numpy as np

from gbump.model.engines.attributes import accumulate, unit
from gbump.model.engines.base import describe
from gbump.model.engines.ops import BLEND, DOT, LOOKUP, NORMALIZE, POWER, TEXTURE, Ops, interpolated


def tangent_space(frame, vectors):
    """World vectors (V, 3) in the frames (T, B, N) (each (V, 3)) → (V, 3)."""
    return np.stack([np.einsum("ij,ij->i", axis, vectors) for axis in frame], 1)


def shade(attrs):
    frame = attrs.vertex_frame
    lights, halves = [], []
    for l_vec in attrs.light_direction:
        l_world = np.broadcast_to(l_vec, attrs.vertex_view.shape)
        lights.append(unit(attrs.interpolate(tangent_space(frame, l_world))))
        halves.append(unit(attrs.interpolate(tangent_space(frame, unit(l_world + attrs.vertex_view)))))
    return accumulate(attrs, attrs.bump, lights, halves)


OPS = Ops(
    fragment_terms=(
        ("read b", LOOKUP),
        ("texture", TEXTURE),
    ),
    light_terms=(
        ("interpolate L, H", interpolated(6)),
        ("normalize L, H", NORMALIZE * 2),
        ("b·L, b·H", DOT * 2),
        ("power", POWER),
        ("blend", BLEND),
    ),
)

ENGINE = describe("sgi", OPS, shade)
