"""The fragment stage's error bound, kept on disk: every render asks for it, and it takes seconds.

:func:`~gbump.model.spec.bounds.fragment_error_bound` is a pure function of
the configuration, the shininess and the number of lights, and of the code
that derives it. :func:`stage_bounds` keys it by the
digest of all of these (the sources of ``model/spec`` and ``model/config.py``,
so a change to the derivation or to anything it reads is a new key) and
stores the fields under the cache root; within a process it is kept in memory.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np

from gbump.model import cache, config
from gbump.model.config import EngineConfig
from gbump.model.spec.bounds import StageBounds, fragment_error_bound

__all__ = ["stage_bounds"]

_BOUNDS = cache.DiskCache("bounds", 8 << 20)
_FIELDS = tuple(field.name for field in dataclasses.fields(StageBounds))


@functools.cache
def _code() -> bytes:
    files = sorted(Path(__file__).parent.glob("*.py")) + [Path(config.__file__)]
    return b"".join(path.read_bytes() for path in files)


def stage_bounds(cfg: EngineConfig, shininess: float, lights: int | None = None) -> StageBounds:
    """``fragment_error_bound(cfg, shininess, lights)``, from the cache when it holds it."""
    return _cached(cfg, float(shininess), cfg.n_lights if lights is None else int(lights))


@functools.cache
def _cached(cfg: EngineConfig, shininess: float, lights: int) -> StageBounds:
    key = cache.digest(cfg.to_toml(), shininess, lights, _code())
    entry = _BOUNDS.load(key)
    if entry is not None and tuple(entry.get("names", ())) == _FIELDS:
        values = dict(zip(_FIELDS, entry["values"].tolist()))
        return StageBounds(**{**values, "lights": int(values["lights"])})
    bounds = fragment_error_bound(cfg, shininess, lights)
    _BOUNDS.store(key, {"names": np.array(_FIELDS),
                        "values": np.array([getattr(bounds, name) for name in _FIELDS], dtype=np.float64)})
    return bounds
