"""Range audit of the fixed-point fragment stage: every value inside its documented width.

``docs/numerics.md`` sizes each signal of the stage so that nothing can
wrap. :func:`audit_stream` recomputes the signals of a stream with the
model's own stage functions, on the fragments and light slots the stage
evaluates, and returns the lowest and highest value each one took beside
the range its width allows; :func:`overflows` lists the ones outside. The
RTL truncates only where the model saturates first, so a stream whose
values all fit and whose RTL colours equal the model's has wrapped nowhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbump.model.spec.fast_stage import unperturbed_fragments
from gbump.model.spec.fragment import (diffuse_intensity, fetch_normals, interpolate_vector, light_enables,
                                  modulate_k, power_address, raw_dot, specular_intensity)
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


class _Audit(dict):
    def see(self, name, values, limits):
        values = np.asarray(values, dtype=np.int64)
        if not values.size:
            return
        low, high = int(values.min()), int(values.max())
        if name in self:
            low, high = min(low, self[name].low), max(high, self[name].high)
        self[name] = Range(low, high, *limits)


def audit_stream(stream: FragmentStream) -> dict:
    """``{signal: Range}`` over the stream (signal names as in ``docs/numerics.md``)."""
    cfg, frags, tri = stream.cfg, stream.fragments, stream.triangles
    audit = _Audit()
    t = frags["triangle"].astype(np.intp)
    palette_of = tri["palette"][t] if cfg.normal_source == "palette" else None
    normals = fetch_normals(cfg, frags, stream.palette, palette_of)
    audit.see("B", normals, _signed(cfg.normal_bits))
    audit.see("gouraud", frags["gouraud"], _unsigned(cfg.color_bits))
    audit.see("texel", frags["texel"], _unsigned(cfg.color_bits))
    enabled = light_enables(cfg, tri["enable"][t], unperturbed_fragments(stream))
    tables = np.asarray(stream.power_tables, dtype=np.int64)
    audit.see("power table entry", tables, _unsigned(cfg.power_data_bits))
    acc = {"acc_d": np.zeros((len(frags), 3), np.int64), "acc_s": np.zeros((len(frags), 3), np.int64)}
    bary = frags["bary"].astype(np.int64).T if "bary" in frags.dtype.names else None
    intensity = _unsigned(cfg.intensity_bits)
    for i in range(cfg.n_lights):
        on = enabled[:, i]
        ti = t[on]
        k = tri["k"][ti, i].astype(np.int64)
        audit.see("k", k, _unsigned(cfg.k_bits))
        units = []
        if cfg.diffuse_unit:
            dot = raw_dot(normals[on], _vector(cfg, tri, "light", i, ti, bary, on))
            units.append(("diffuse", "acc_d", dot, diffuse_intensity(cfg, dot), tri["diffuse_color"][ti, i]))
        if cfg.specular_unit:
            dot = raw_dot(normals[on], _vector(cfg, tri, "half", i, ti, bary, on))
            addr = power_address(cfg, dot)
            audit.see("power address", addr, _unsigned(cfg.power_addr_bits))
            fs = specular_intensity(cfg, tables, tri["power_table"][ti], addr)
            units.append(("specular", "acc_s", dot, fs, tri["specular_color"][ti, i]))
        for unit, acc_name, dot, value, colour in units:
            audit.see(f"P ({unit})", dot, _signed(cfg.dot_bits))
            audit.see(f"f{unit[0]}", value, intensity)
            modulated = modulate_k(cfg, value, k)
            audit.see(f"f{unit[0]}·k", modulated, intensity)
            term = modulated[:, None] * colour.astype(np.int64)
            audit.see(f"term ({unit})", term, _unsigned(cfg.term_bits))
            acc[acc_name][on] += term
    for name, values in acc.items():
        audit.see(name, values, _unsigned(cfg.accum_bits))
    return dict(audit)


def _vector(cfg, tri, name, i, ti, bary, on):
    if bary is not None and f"{name}_vertex" in tri.dtype.names:
        vertices = tri[f"{name}_vertex"][ti, i].astype(np.int64).transpose(1, 2, 0)
        return interpolate_vector(cfg, vertices, bary[:, on]).T
    return tri[name][ti, i].astype(np.int64)


def overflows(audit: dict) -> list[str]:
    """The signals whose values left their width, as readable lines."""
    return [f"{name}: {r.low}..{r.high} outside {r.floor}..{r.ceiling}" for name, r in audit.items() if not r.fits]
