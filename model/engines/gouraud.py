"""The cost of the Gouraud bump engine itself, for the comparison with the surveyed ones.

It renders through the fixed-point fragment stage (``gbump render``'s
modes); its arithmetic per fragment follows from the configuration:

- per fragment: the palette read (palette mode) and the texture
  modulation; with an interpolated vector, the barycentric weights (two
  interpolated, the third is 1 minus their sum);
- per light: the dot products ``B·L``, ``B·H``, the power-table read and the
  blend, and per interpolated vector ``Σ w_j V_j`` (9 multiplies).
  The power-table address ``x·(2^a − 1)`` is a shift and a subtraction.
"""

from __future__ import annotations

from gbump.model.config import EngineConfig
from gbump.model.spec.record_fields import interpolates
from gbump.model.engines import GOURAUD as NAME
from gbump.model.engines.ops import DOT, LOOKUP, POWER, TEXTURE, OpCount, Ops, interpolated

__all__ = ["NAME", "TITLE", "gouraud_ops"]

TITLE = "Gouraud bump mapping (this engine)"


def gouraud_ops(cfg: EngineConfig) -> Ops:
    fragment = [("texture", TEXTURE)]
    if cfg.normal_source == "palette":
        fragment.insert(0, ("palette read", LOOKUP))
    if interpolates(cfg):
        fragment.append(("barycentric weights", interpolated(2)))
    light = []
    if cfg.diffuse_unit:
        if cfg.light_vector == "interpolated":
            light.append(("L = Σ w_j L_j", OpCount(mul=9)))
        light += [("B·L", DOT), ("fd·k, × Ld", OpCount(mul=4))]
    if cfg.specular_unit:
        if cfg.half_vector == "interpolated":
            light.append(("H = Σ w_j H_j", OpCount(mul=9)))
        light += [("B·H", DOT), ("power", POWER), ("fs·k, × Ls", OpCount(mul=4))]
    return Ops(tuple(fragment), tuple(light))
