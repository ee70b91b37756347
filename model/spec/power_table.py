"""The specular power table: ``x**s`` sampled for one shininess at a time.

The table is *data*: the geometry stage builds it from the material's
shininess and loads it into the hardware like a colour LUT. The fragment
stage takes table contents, never a shininess, so that a reload between
triangles is an event of the stream, as it is for the RTL.
"""

from __future__ import annotations

import math

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError

__all__ = ["power_table", "check_shininess"]


def check_shininess(shininess, where: str = "shininess") -> float:
    value = float(shininess)
    if not math.isfinite(value) or value < 0:
        raise GbumpError(f"{where} must be a finite number >= 0, not {shininess!r}")
    return value


def power_table(cfg: EngineConfig, shininess: float) -> np.ndarray:
    """Entries ``round((j / (2**a - 1)) ** s · 2**(d-1))`` for j = 0 .. 2**a - 1.

    Entry 0 is ``0**s``: 0, except for s = 0 where ``0**0 = 1`` (a constant
    table, as ``x**0`` is 1 everywhere). Sampling at ``j / (2**a - 1)`` puts the
    first and last entries exactly at x = 0 and x = 1, so the highlight peak is
    exact; the address is rounded to the nearest sample (``power_address``).
    """
    s = check_shininess(shininess)
    x = np.arange(cfg.power_entries, dtype=np.float64) / (cfg.power_entries - 1)
    return np.floor(np.power(x, s) * cfg.power_one + 0.5).astype(np.int64)
