"""What every surveyed engine is: a name, a documented cost and a shading function."""

from __future__ import annotations

from typing import Callable

import numpy as np

from gbump.model.engines import descriptions
from gbump.model.spec.fragment import combine_float
from gbump.model.engines.attributes import FragmentAttributes
from gbump.model.engines.ops import Ops
from gbump.model.values import value

__all__ = ["Engine", "OTHER_LIGHTS", "describe", "engine_colors", "slopes"]

# How an engine lights the lights that do not react to the bump map: per pixel with the
# interpolated normal (it has a world-space normal per pixel), or by the Gouraud colour.
OTHER_LIGHTS = ("pixel", "gouraud")


@value
class Engine:
    """One surveyed bump engine (paper, section 3).

    Attributes
    ----------
    name : str
        The ``--engine`` name.
    title : str
        Who built it, as the paper cites it.
    method : str
        One line: how the perturbed normal and the light vectors are formed.
    other_lights : str
        ``"pixel"`` or ``"gouraud"`` (see ``OTHER_LIGHTS``).
    state : str
        The work done outside the fragment loop (per vertex, triangle or frame).
    ops : Ops
        The documented per-fragment cost.
    shade : callable
        ``shade(attrs) -> (acc_d, acc_s)``: the bump lights' diffuse and specular
        sums (each (N, 3)) for a :class:`FragmentAttributes`.
    """

    name: str
    title: str
    method: str
    other_lights: str
    state: str
    ops: Ops
    shade: Callable

    def __post_init__(self):
        if self.other_lights not in OTHER_LIGHTS:
            raise ValueError(f"Engine.other_lights must be one of {OTHER_LIGHTS}, not {self.other_lights!r}")


def describe(name: str, ops: Ops, shade: Callable, **facts) -> Engine:
    """The engine ``name`` as ``model/engines/engines.toml`` describes it, with its cost and
    shading function; ``facts`` fill the ``{placeholders}`` of its description."""
    text = {key: value.format(**facts) for key, value in descriptions()[name].items()}
    return Engine(name=name, ops=ops, shade=shade, **text)


def engine_colors(engine: Engine, attrs: FragmentAttributes) -> np.ndarray:
    """Float colours (N, 3) of the frame's fragments: the bump lights blended as the paper blends them."""
    cfg = attrs.cfg
    acc_d, acc_s = engine.shade(attrs)
    if not cfg.diffuse_unit:
        acc_d = np.zeros_like(acc_d)
    if not cfg.specular_unit:
        acc_s = np.zeros_like(acc_s)
    base = attrs.pixel_lighting if engine.other_lights == "pixel" else attrs.gouraud
    return combine_float(cfg, base, attrs.texel, acc_d, acc_s)


def slopes(bump):
    """The height field's slopes ``(h_u, h_v)`` (each (N,)) of tangent-space normals
    ``(−h_u, −h_v, 1)/|…|`` (Equation 2); a normal's z is positive."""
    z = np.maximum(bump[:, 2], 1e-6)
    return -bump[:, 0] / z, -bump[:, 1] / z
