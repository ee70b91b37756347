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

__all__ = ["power_table", "power_samples", "check_shininess"]


def check_shininess(shininess, where: str = "shininess") -> float:
    value = float(shininess)
    if not math.isfinite(value) or value < 0:
        raise GbumpError(f"{where} must be a finite number >= 0, not {shininess!r}")
    return value


def power_samples(cfg: EngineConfig) -> np.ndarray:
    """The B·H each entry samples, for the configuration's addressing (float64, exact).

    ``linear``: entry j holds x = j / (2**a - 1), so entries sit exactly at
    x = 0 and x = 1. ``log``: the address counts octaves of y = 1 - x, like a
    small float with ``power_octave_bits`` exponent bits and
    ``power_mantissa_bits`` M-steps per octave: address ``e·M + j`` holds
    y = 2**(e-K) (1 + j/M) for e >= 1 and y = 2**(1-K) j/M for e = 0 (K
    octaves). Entry 0 sits at x = 1 and the steps halve in every octave
    towards it; x below the last entry's reads the last entry.
    ``power_address`` (model/spec/fragment.py) computes the address of either.
    """
    entries = np.arange(cfg.power_entries, dtype=np.int64)
    if cfg.power_addressing == "linear":
        return entries / (cfg.power_entries - 1)
    k, mantissa = cfg.power_octaves, 1 << cfg.power_mantissa_bits
    octave, step = entries >> cfg.power_mantissa_bits, entries & (mantissa - 1)
    y = np.where(octave == 0, np.ldexp(step / mantissa, 1 - k), np.ldexp(1.0 + step / mantissa, octave - k))
    return 1.0 - y


def power_table(cfg: EngineConfig, shininess: float) -> np.ndarray:
    """Entries ``round(x_j ** s · 2**(d-1))`` at the samples x_j of :func:`power_samples`.

    ``0**s`` is 0, except for s = 0 where ``0**0 = 1`` (a constant table, as
    ``x**0`` is 1 everywhere). Linear addressing puts the first and last
    entries exactly at x = 0 and x = 1; log addressing puts entry 0 at x = 1.
    Either way the highlight peak is exact.
    """
    s = check_shininess(shininess)
    return np.floor(np.power(power_samples(cfg), s) * cfg.power_one + 0.5).astype(np.int64)
