"""The search space of ``gbump explore``: one axis per field of :class:`EngineConfig`.

The axes are read off the fields' metadata (an integer's range, a flag, a
choice), so a field added to the configuration joins the search by itself.
Held at the base are only the rasterizer's widths (:data:`HELD`): they shape
the fragments the engine receives, not the engine the gate count measures;
and ``unit_switch``, which carries what a scene's materials ask for: on a
scene that switches no unit off it changes no image and only adds gates.
A space may be narrowed to a sweep's ``[values]`` (``--space``), which makes
it small enough to search as a grid.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass

from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError

__all__ = ["HELD", "Space", "full_space", "sweep_space"]

HELD = ("subpixel_bits", "depth_bits", "color_dda_frac_bits", "unit_switch")


@dataclass(frozen=True)
class Space:
    """``base`` with each field of ``axes`` (name to its candidate values) free."""

    base: EngineConfig
    axes: dict

    def config(self, params: dict) -> EngineConfig | None:
        """The configuration of one choice of every axis; None if the fields contradict each other."""
        try:
            return self.base.replace(**params)
        except ConfigError:
            return None

    def contains(self, cfg: EngineConfig) -> bool:
        return all(getattr(cfg, name) in values for name, values in self.axes.items()) and all(
            getattr(cfg, f.name) == getattr(self.base, f.name)
            for f in dataclasses.fields(cfg) if f.name not in self.axes)

    def params(self, cfg: EngineConfig) -> dict:
        return {name: getattr(cfg, name) for name in self.axes}

    @property
    def size(self) -> int:
        """Combinations of the axes (valid or not)."""
        return math.prod(len(values) for values in self.axes.values())

    def grid(self) -> list:
        """Every valid configuration of the space, in axis order."""
        names = list(self.axes)
        configs = (self.config(dict(zip(names, combo))) for combo in itertools.product(*self.axes.values()))
        return [cfg for cfg in configs if cfg is not None]


def _values(f):
    meta = f.metadata
    if meta["kind"] == "int":
        lo, hi = meta["range"]
        return list(range(lo, hi + 1))
    if meta["kind"] == "bool":
        return [False, True]
    return list(meta["choices"])


def full_space(base: EngineConfig, min_lights: int = 1) -> Space:
    """Every field but :data:`HELD` free over its whole range; at least ``min_lights`` light slots
    (the most bump lights of the scenes the points are rendered on)."""
    axes = {f.name: _values(f) for f in dataclasses.fields(EngineConfig) if f.name not in HELD}
    axes["n_lights"] = [n for n in axes["n_lights"] if n >= min_lights]
    if not axes["n_lights"]:
        raise ConfigError(f"the scenes need {min_lights} bump-light slots, more than an engine can have")
    return Space(base, axes)


def sweep_space(spec, base: EngineConfig) -> Space:
    """The space of a gate sweep's ``[values]`` around its ``[base]`` (``gbump gates --sweep``'s format)."""
    return Space(spec.start(base), {name: list(values) for name, values in spec.values.items()})
