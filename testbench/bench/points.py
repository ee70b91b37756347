"""The configurations ``gbump bench`` measures: engine widths, normal source and bump filter.

A :class:`BenchPoint` is an engine configuration plus the bump-map filter the
scenes are rendered with (the filter belongs to a scene's bump map, not to the
engine; palette mode takes nearest filtering only). ``FULL`` varies one thing
at a time around the default engine and adds a lean and an accurate corner;
``QUICK`` is a small sweep for smoke runs.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError, SceneError
from gbump.model.scene.description import Scene

__all__ = ["BenchPoint", "FULL", "QUICK", "SWEEPS", "FIELDS", "select_points", "point_scene", "fits", "check_fits"]

# The configuration fields the benchmark's tables show.
FIELDS = ("normal_source", "normal_bits", "vector_bits", "light_bits", "color_bits", "power_addr_bits",
          "power_data_bits")


@dataclass(frozen=True)
class BenchPoint:
    """One engine configuration and the bump filter its scenes use."""

    name: str
    cfg: EngineConfig
    bump_filter: str = "nearest"

    def __post_init__(self):
        if self.bump_filter not in ("nearest", "bilinear"):
            raise ConfigError(f"bench point '{self.name}': bump filter must be 'nearest' or 'bilinear', "
                              f"not {self.bump_filter!r}")
        if self.bump_filter == "bilinear" and self.cfg.normal_source == "palette":
            raise ConfigError(f"bench point '{self.name}': palette mode takes nearest bump filtering only")


def _point(name, bump_filter="nearest", **fields):
    return BenchPoint(name, EngineConfig(**fields), bump_filter)


FULL = (
    _point("default"),
    _point("normal-6", normal_bits=6),
    _point("normal-8", normal_bits=8),
    _point("normal-12", normal_bits=12),
    _point("normal-16", normal_bits=16),
    _point("vector-10", vector_bits=10),
    _point("vector-12", vector_bits=12),
    _point("vector-16", vector_bits=16),
    _point("light-8", light_bits=8),
    _point("light-14", light_bits=14),
    _point("colour-6", color_bits=6),
    _point("colour-10", color_bits=10),
    _point("table-64", power_addr_bits=6),
    _point("table-1024", power_addr_bits=10),
    _point("entry-6", power_data_bits=6),
    _point("entry-8", power_data_bits=8),
    _point("direct", normal_source="direct"),
    _point("direct-bilinear", "bilinear", normal_source="direct"),
    _point("lean", normal_bits=8, vector_bits=10, light_bits=10, power_addr_bits=6, power_data_bits=7),
    _point("accurate", "bilinear", normal_source="direct", normal_bits=16, vector_bits=16, light_bits=16,
           intensity_frac_bits=12, power_addr_bits=10, power_data_bits=12),
)

QUICK = tuple(p for p in FULL if p.name in ("default", "direct-bilinear", "lean"))

SWEEPS = {"full": FULL, "quick": QUICK}


def select_points(points, names) -> tuple:
    """The points of ``points`` named in ``names`` (all when ``names`` is empty), in sweep order."""
    if not names:
        return tuple(points)
    known = {p.name: p for p in points}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ConfigError(f"unknown bench point {', '.join(map(repr, unknown))}; "
                          f"known: {', '.join(known)}")
    return tuple(p for p in points if p.name in names)


def point_scene(scene: Scene, point: BenchPoint) -> Scene:
    """``scene`` with every bump map filtered as ``point`` says."""
    objects = tuple(dataclasses.replace(obj, bump=dataclasses.replace(obj.bump, filter=point.bump_filter))
                    for obj in scene.objects)
    return dataclasses.replace(scene, objects=objects)


def fits(scene: Scene, point: BenchPoint) -> bool:
    """Whether the engine has a light slot for every bump light of ``scene``."""
    return len(scene.bump_lights) <= point.cfg.n_lights


def check_fits(scene: Scene, point: BenchPoint) -> None:
    if not fits(scene, point):
        raise SceneError(f"{scene.source}: {len(scene.bump_lights)} bump lights do not fit the "
                         f"{point.cfg.n_lights} light slots of bench point '{point.name}'")
