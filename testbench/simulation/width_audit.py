"""Range audit of the fixed-point fragment stage: every value inside its documented width.

``docs/numerics.md`` sizes each signal of the stage so that nothing can
wrap. :func:`audit_stream` runs the model's fragment stage on a stream with
a probe that watches every signal on the fragments and light slots the
stage evaluates, and returns the lowest and highest value each one took beside
the range its width allows; :func:`overflows` lists the ones outside. The
RTL truncates only where the model saturates first, so a stream whose
values all fit and whose RTL colours equal the model's has wrapped nowhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbump.model.spec.fragment import StageProbe, fragment_stage_fixed
from gbump.model.spec.records import FragmentStream

__all__ = ["Range", "audit_stream", "overflows"]


@dataclass
class Range:
    """Values a signal took (``low`` .. ``high``) and what its width holds (``floor`` .. ``ceiling``)."""

    low: int
    high: int
    floor: int
    ceiling: int

    @property
    def fits(self) -> bool:
        return self.floor <= self.low and self.high <= self.ceiling


def _signed(bits):
    return -(1 << (bits - 1)), (1 << (bits - 1)) - 1


def _unsigned(bits):
    return 0, (1 << bits) - 1


# The range each signal's width holds, by the name the fragment stage shows it under.
_LIMITS = {
    "B": lambda cfg: _signed(cfg.normal_bits),
    "gouraud": lambda cfg: _unsigned(cfg.color_bits),
    "texel": lambda cfg: _unsigned(cfg.color_bits),
    "power table entry": lambda cfg: _unsigned(cfg.power_data_bits),
    "power address": lambda cfg: _unsigned(cfg.power_addr_bits + cfg.power_weight_frac),
    **{f"P ({unit})": lambda cfg, unit=unit: _signed(cfg.dot_bits_of(unit)) for unit in ("diffuse", "specular")},
    **{name: lambda cfg: _unsigned(cfg.intensity_bits) for name in ("fd", "fs")},
    **{f"term ({unit})": lambda cfg: _unsigned(cfg.term_bits) for unit in ("diffuse", "specular")},
    **{name: lambda cfg: _unsigned(cfg.accum_bits) for name in ("acc_d", "acc_s")},
}


class _Audit(StageProbe):
    """Watches the specification run: the lowest and highest value of each signal."""

    def __init__(self, cfg):
        self.cfg, self.ranges = cfg, {}

    def chunk(self, inputs, frags):
        self.see("B", inputs.normals)
        self.see("gouraud", frags["gouraud"])
        self.see("texel", frags["texel"])
        self.see("power table entry", inputs.tables)

    def see(self, name, values, where=None):
        values = np.asarray(values, dtype=np.int64)
        if where is not None:
            values = values[..., where]
        if not values.size:
            return
        low, high = int(values.min()), int(values.max())
        if name in self.ranges:
            low, high = min(low, self.ranges[name].low), max(high, self.ranges[name].high)
        self.ranges[name] = Range(low, high, *_LIMITS[name](self.cfg))


def audit_stream(stream: FragmentStream) -> dict:
    """``{signal: Range}`` over the stream (signal names as in ``docs/numerics.md``)."""
    audit = _Audit(stream.cfg)
    fragment_stage_fixed(stream, probe=audit)
    return audit.ranges


def overflows(audit: dict) -> list[str]:
    """The signals whose values left their width, as readable lines."""
    return [f"{name}: {r.low}..{r.high} outside {r.floor}..{r.ceiling}" for name, r in audit.items() if not r.fits]
