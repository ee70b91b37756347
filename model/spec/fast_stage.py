"""The fixed-point fragment stage, computed only where it can change a bit.

``fragment_stage_fast(stream, stats)`` returns exactly what
``fragment_stage_fixed`` (the specification, ``model/spec/fragment.py``) returns,
colours and event counts alike, from the same stage functions. The
specification evaluates every light slot on every fragment and masks the
disabled ones, which keeps it short; this stage skips the work whose result
is known:

``enabled_only``
    a light slot is evaluated only on the fragments where it is enabled:
    lights culled per triangle (``model/skip/cones.py``), triangles whose lights are
    all off, fragments the configuration's ``skip_unperturbed`` passes unlit;
``black_colour``
    a unit's power-table look-up and colour product are left out
    on fragments whose light colour (k × light × material colour) is black: the
    term is 0. The dot product still runs when event counts are wanted, as the
    clamp counts need it.

Whatever the shortcuts, a unit's term is left out on the fragments whose
colour fragment switches the unit off (``unit_switch``): there it is 0 by
the specification, which counts no event of that unit either.

``fast_path_work(stream)`` counts the fragment-light operations each of
these saves against the specification.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.fragment import (StageInputs, diffuse_intensity, enabled_slots, fetch_normals, passes_unlit,
                                       power_address, run_fixed_stage, slot_vector,
                                       specular_intensity)
from gbump.model.spec.records import FragmentStream

__all__ = ["FAST_PATHS", "fragment_stage_fast", "fast_path_work", "unlit_fragments", "fragments_per_triangle"]

FAST_PATHS = ("enabled_only", "black_colour")

# Below this share of enabled fragments a light slot is worth gathering; above it, masking is cheaper.
_GATHER_SHARE = 0.8


def fragment_stage_fast(stream: FragmentStream, stats: dict | None = None, paths=FAST_PATHS):
    """Colours (N, 3) uint16, equal bit for bit to ``fragment_stage_fixed(stream, stats)``.

    ``paths`` names the shortcuts taken (a subset of :data:`FAST_PATHS`; none
    gives the specification's work, for measuring what each saves). The
    specification's driver runs the stage; this module supplies only how a
    light slot is evaluated.
    """
    unknown = set(paths) - set(FAST_PATHS)
    if unknown:
        raise ValueError(f"unknown fast paths {sorted(unknown)}; known: {', '.join(FAST_PATHS)}")
    return run_fixed_stage(stream, partial(_fast_slot, frozenset(paths)), stats)


def _count(stats, name, mask):
    if stats is not None:
        stats[name] += int(np.count_nonzero(mask))


class _Slot:
    """One light slot's operands on the fragments it is evaluated on.

    ``rows`` is None when the whole chunk is evaluated, ``mask`` then marks the
    enabled fragments (None: all of them); otherwise ``rows`` are the gathered
    enabled fragments' indices.
    """

    def __init__(self, inputs: StageInputs, i, on, count, gather):
        self.rows = np.flatnonzero(on) if gather else None
        pick = slice(None) if self.rows is None else self.rows
        self.mask = on if self.rows is None and count < len(on) else None
        self.t = inputs.t[pick]
        self.normals = inputs.normals[:, pick]
        self.bary = None if inputs.bary is None else inputs.bary[:, pick]
        self.counted = on if self.mask is not None else np.ones(len(self.t), bool)
        self.cfg, self.tri, self.i = inputs.cfg, inputs.tri, i
        self.off = {unit: None if off is None or not off.any() else off[pick] for unit, off in inputs.off.items()}

    def dot(self, name):
        v, b = slot_vector(self.cfg, self.tri, name, self.i, self.t, self.bary), self.normals
        out = b[0] * v[0]
        part = b[1] * v[1]
        out += part
        out += np.multiply(b[2], v[2], out=part)
        return out

    def counted_by(self, unit):
        """The slot's fragments whose events ``unit`` counts: not those that switch it off."""
        off = self.off[unit]
        return self.counted if off is None else self.counted & ~off

    def live(self, unit, black):
        """Indices (into the slot's fragments) whose ``unit`` term can be nonzero, or None for all
        of them: not switched off and (``black``, the shortcut) of a colour that is not black."""
        name, off = f"{unit}_color", self.off[unit]
        if not black and off is None:
            return None
        per_triangle = np.any(self.tri[name][self.i] != 0, axis=0) if black else None
        if off is None and (not len(self.t) or per_triangle[self.t[0]:self.t[-1] + 1].all()):
            return None  # fragments are ordered by triangle: no black one in the chunk's range
        live = per_triangle.take(self.t) if black else np.ones(len(self.t), bool)
        if off is not None:
            live &= ~off
        if self.mask is not None:
            live &= self.mask
            if np.array_equal(live, self.mask):
                return None
        elif live.all():
            return None
        return np.flatnonzero(live)

    def add_term(self, acc, intensity, name, live):
        """acc += I · colour on the slot's live, enabled fragments (``intensity`` already on ``live``)."""
        if live is not None and not len(live):
            return
        t, mask = self.t, self.mask
        if live is not None:
            t, mask = t[live], None
        colour = self.tri[name][self.i].take(t, axis=1)
        if mask is not None:
            intensity = intensity * mask
        term = np.multiply(colour, intensity, out=colour)   # the gathered colour is ours to overwrite
        rows = self.rows if live is None else (live if self.rows is None else self.rows[live])
        if rows is None:
            acc += term
        else:
            acc[:, rows] += term


def _wanted(live, stats) -> bool:
    """Whether a unit's dot product must run: some colour is not black, or the clamp events are counted."""
    return live is None or len(live) > 0 or stats is not None


def _fast_slot(paths, inputs: StageInputs, i, acc_d, acc_s, stats, probe):
    cfg, tables = inputs.cfg, inputs.tables
    on = inputs.enabled[:, i]
    fast = "enabled_only" in paths
    count = int(np.count_nonzero(on)) if fast else -1
    if count == 0:
        return
    slot = _Slot(inputs, i, on, count, fast and count < _GATHER_SHARE * len(on))
    black = "black_colour" in paths
    if cfg.diffuse_unit:
        live = slot.live("diffuse", black)
        if _wanted(live, stats):
            fd = diffuse_intensity(cfg, slot.dot("light"), slot.counted_by("diffuse"), stats)
            slot.add_term(acc_d, fd if live is None else fd[live], "diffuse_color", live)
    if cfg.specular_unit:
        live = slot.live("specular", black)
        if _wanted(live, stats):
            addr = power_address(cfg, slot.dot("half"), slot.counted_by("specular"), stats)
            # One table: a plain 1-D gather instead of a 2-D one.
            table_of = slot.tri["power_table"].take(slot.t) if len(tables) > 1 else 0
            if live is not None:
                addr = addr[live]
                table_of = table_of if len(tables) == 1 else table_of[live]
            slot.add_term(acc_s, specular_intensity(cfg, tables, table_of, addr), "specular_color", live)


# --- what the shortcuts save ------------------------------------------------------------------

def unlit_fragments(stream: FragmentStream) -> np.ndarray:
    """(N,) the fragments the light loop passes unlit: unperturbed ones under ``skip_unperturbed``,
    and those that switch every unit off (:func:`passes_unlit`); none without either option."""
    cfg, frags = stream.cfg, stream.fragments
    if not (cfg.skip_unperturbed or cfg.unit_switch):
        return np.zeros(len(frags), bool)
    normals = None
    if cfg.skip_unperturbed:
        palette_of = stream.triangles["palette"][frags["triangle"]] if cfg.normal_source == "palette" else None
        normals = fetch_normals(cfg, frags, stream.palette, palette_of)
    return passes_unlit(cfg, frags, normals)


def fragments_per_triangle(stream: FragmentStream, skipped=None):
    """(T,) fragments of each triangle that blend, and (T,) those the light loop passes unlit."""
    t = np.ascontiguousarray(stream.fragments["triangle"])
    if skipped is None:
        skipped = unlit_fragments(stream)
    total = np.bincount(t, minlength=len(stream.triangles))
    if not skipped.any():
        return total, np.zeros_like(total)
    passed = np.bincount(t[skipped], minlength=len(stream.triangles))
    return total - passed, passed


def fast_path_work(stream: FragmentStream, counts=None) -> dict:
    """Fragment-light operations (one unit, one light, one fragment) of the specification,
    and how many of them each shortcut of :func:`fragment_stage_fast` leaves out
    (every shortcut on). ``counts`` is :func:`fragments_per_triangle`, if at hand."""
    cfg: EngineConfig = stream.cfg
    tri = stream.triangles
    blending, passed = counts if counts is not None else fragments_per_triangle(stream)
    units = [name for name, present in (("diffuse_color", cfg.diffuse_unit), ("specular_color", cfg.specular_unit))
             if present]
    evaluated = enabled_slots(cfg, tri["enable"]) * blending[:, None]            # (T, n) per unit
    total = int(blending.sum() + passed.sum()) * cfg.n_lights * len(units)
    black = sum(int((evaluated * ~np.any(tri[name] != 0, axis=-1)).sum()) for name in units)
    return {"specification": total, "enabled_only": total - int(evaluated.sum()) * len(units),
            "black_colour": black}
