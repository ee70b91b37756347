"""Per-fragment arithmetic: what each bump engine adds to a rasterizer.

An engine's cost is written as named terms, so that the count is its own
documentation (``docs/engines.md`` prints the terms). What is counted, the
same way for every engine:

- ``mul``, ``div``, ``sqrt``: multiplies, divides (a reciprocal is one) and
  square roots. Additions, subtractions, comparisons, clamps and shifts are
  free.
- ``lookup``: table or texture reads other than the colour texture (bump map,
  palette, power table, environment map); a filtered read is one.
- ``interp``: attribute components interpolated per fragment beyond the
  colour and the texture coordinate every Gouraud rasterizer has. A
  perspective-correct component also costs one multiply (by the pixel's w,
  whose reciprocal the texture unit already forms); the terms list it.

The blend that every engine ends with is counted for all of them: per light
``I·k`` for both intensities and the product with the two light colours
(8 multiplies), per fragment the texture modulation (3).
"""

from __future__ import annotations

from gbump.model.values import value

__all__ = ["OpCount", "Ops", "interpolated", "PIXEL_LIGHT_TERMS", "NORMALIZE", "DOT", "CROSS", "LOOKUP", "TEXTURE", "BLEND",
           "VIEW_VECTOR", "HALF_VECTOR", "POWER"]

FIELDS = ("mul", "div", "sqrt", "lookup", "interp")


@value
class OpCount:
    """Counts of each kind of operation (see the module's docstring)."""

    mul: int = 0
    div: int = 0
    sqrt: int = 0
    lookup: int = 0
    interp: int = 0

    def __add__(self, other: "OpCount") -> "OpCount":
        return OpCount(*(getattr(self, f) + getattr(other, f) for f in FIELDS))

    def __mul__(self, times: int) -> "OpCount":
        return OpCount(*(getattr(self, f) * times for f in FIELDS))

    __rmul__ = __mul__

    def as_dict(self) -> dict:
        return {f: getattr(self, f) for f in FIELDS}

    def text(self) -> str:
        """Compact form, e.g. ``14 mul, 1 lookup``; ``-`` for nothing."""
        parts = [f"{getattr(self, f)} {f}" for f in FIELDS if getattr(self, f)]
        return ", ".join(parts) or "-"


def _total(terms) -> OpCount:
    total = OpCount()
    for _, count in terms:
        total = total + count
    return total


@value
class Ops:
    """An engine's cost: named terms per fragment (whatever the lights) and per fragment per light."""

    fragment_terms: tuple
    light_terms: tuple

    @property
    def per_fragment(self) -> OpCount:
        return _total(self.fragment_terms)

    @property
    def per_light(self) -> OpCount:
        return _total(self.light_terms)

    def total(self, lights: int) -> OpCount:
        """Everything one fragment costs with ``lights`` bump lights."""
        return self.per_fragment + self.per_light * lights


def interpolated(components: int) -> OpCount:
    """Perspective-correct interpolation of ``components`` values: one multiply each."""
    return OpCount(mul=components, interp=components)


NORMALIZE = OpCount(mul=6, div=1, sqrt=1)   # |v|² (3), 1/sqrt (1 + 1), scale (3)
DOT = OpCount(mul=3)
CROSS = OpCount(mul=6)
LOOKUP = OpCount(lookup=1)
POWER = LOOKUP                               # x^s through a power table
TEXTURE = OpCount(mul=3)                     # colour × texel
BLEND = OpCount(mul=8)                       # fd·k, fs·k, × Ld, × Ls
VIEW_VECTOR = interpolated(3) + NORMALIZE    # V = (E − P)/|E − P| from the interpolated position
HALF_VECTOR = NORMALIZE                      # H = (L + V)/|L + V|

# Per light, every engine that lights a per-pixel normal with per-pixel L and H.
PIXEL_LIGHT_TERMS = (
    ("H = (L + V)/|L + V|", HALF_VECTOR),
    ("N'·L, N'·H", DOT * 2),
    ("power", POWER),
    ("blend", BLEND),
)
