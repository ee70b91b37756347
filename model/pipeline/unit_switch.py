"""The per-fragment switch-off of the blending units (section 4.2): from the materials to two bits a fragment.

"Both blending units can selectively be turned off ... according to the color
information given in the interpolated Gouraud color fragment." The scene
sets it per material (``diffuse_blend``, ``specular_blend``: ``on``, ``off``
or ``facing``, docs/scenes.md); the geometry stage turns that into one flag
per vertex and unit, as it computes the vertex's colour, and the fragment's
bit is that flag interpolated like the colour (perspective-correct) and
rounded: the unit is off where more than half of the weight lies on
vertices that switch it off. ``facing`` switches a unit off at the vertices
whose surface normal faces away from every bump light (N·L ≤ 0), where the
bump blend would light what the surface itself shadows (docs/numerics.md).
"""

from __future__ import annotations

import numpy as np

from gbump.model.config import UNITS
from gbump.model.errors import SceneError

__all__ = ["vertex_switches", "fragment_switches", "check_switches"]


def check_switches(scene, cfg) -> None:
    """A scene that switches a unit off needs an engine that carries the bits: a one-line error naming the key."""
    if cfg.unit_switch:
        return
    for obj in scene.objects:
        for unit in UNITS:
            setting = getattr(obj.material, f"{unit}_blend")
            if setting != "on":
                raise SceneError(f"{scene.source}: key '{obj.key}.material.{unit}_blend': {setting!r} needs an "
                                 "engine with unit_switch = true (the configuration has it false)")


def vertex_switches(scene, geometry) -> dict:
    """Per unit, (V,) whether each vertex switches the unit off; None for a unit no material switches."""
    normals = np.asarray(geometry.normals, dtype=np.float64)
    facing = np.zeros(len(normals), bool)
    for light in scene.bump_lights:
        facing |= normals @ np.asarray(light.direction, dtype=np.float64) > 0.0
    out = {}
    for unit in UNITS:
        settings = [getattr(obj.material, f"{unit}_blend") for obj in geometry.objects]
        if all(setting == "on" for setting in settings):
            out[unit] = None
            continue
        setting = np.array(settings)[geometry.vertex_object]
        out[unit] = (setting == "off") | ((setting == "facing") & ~facing)
    return out


def fragment_switches(frame) -> dict:
    """The fragment records' ``{unit}_off`` columns (N,) of the frame's fragments, for the units some
    material switches (an absent column stays 0: the unit on)."""
    prepared = frame.prepared
    switches = prepared.unit_off or {}
    corners = None
    weights = None
    out = {}
    for unit, off in switches.items():
        if off is None:
            continue
        if corners is None:
            corners = prepared.geometry.triangles[frame.source]
        flags = off[corners]
        mixed = flags.any(axis=1) & ~flags.all(axis=1)
        bits = flags[:, 0].copy()
        if mixed.any():
            # Only fragments of triangles whose vertices disagree need their weights.
            if weights is None:
                weights = frame.weights()
            bits[mixed] = np.einsum("ij,ij->i", weights[mixed], flags[mixed].astype(np.float64)) > 0.5
        out[f"{unit}_off"] = bits
    return out
