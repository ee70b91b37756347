"""The smallest engine that renders one stream bit for bit the same.

``scene_config(cfg, stream)`` drops what a stream never uses: light slots
beyond the most a triangle enables, a blending unit whose every term is zero,
palette entries beyond the highest index, the unit switch when no fragment
switches a kept unit off. ``repack_stream`` rewrites the
stream for that configuration (enabled lights moved to the lowest slots: the
accumulators sum exact integers, so the order of lights cannot change a bit).
``gbump verilog --for-scene`` generates the RTL of the reduced configuration.
"""

from __future__ import annotations

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.fragment import enabled_slots
from gbump.model.spec.records import FragmentStream, fill, fragment_dtype, triangle_dtype

__all__ = ["scene_config", "repack_stream"]


def _used_triangles(stream):
    used = np.zeros(len(stream.triangles), bool)
    used[stream.fragments["triangle"]] = True
    return stream.triangles[used]


def scene_config(cfg: EngineConfig, stream: FragmentStream) -> EngineConfig:
    """``cfg`` reduced to what ``stream`` needs (see the module's docstring)."""
    tri = _used_triangles(stream)
    # A slot adds something only with a colour (k folded in) of a unit the engine has.
    enabled = enabled_slots(cfg, tri["enable"]) & np.any(
        [np.any(tri[f"{unit}_color"] > 0, axis=-1) for unit in cfg.units], axis=0)
    lights = max(int(enabled.sum(axis=1).max(initial=0)), 1)
    diffuse = cfg.diffuse_unit and bool(np.any(enabled & np.any(tri["diffuse_color"] > 0, axis=-1)))
    table_live = np.asarray(stream.power_tables).max(axis=1, initial=0) > 0
    specular = cfg.specular_unit and bool(np.any(
        enabled & np.any(tri["specular_color"] > 0, axis=-1) & table_live[tri["power_table"]][:, None]))
    if not (diffuse or specular):
        diffuse = cfg.diffuse_unit  # an engine needs one unit; it will only ever add zero
        specular = not diffuse
    frags = stream.fragments
    switching = any(keep and f"{unit}_off" in frags.dtype.names and bool(frags[f"{unit}_off"].any())
                    for unit, keep in (("diffuse", diffuse), ("specular", specular)))
    changes = dict(n_lights=lights, diffuse_unit=diffuse, specular_unit=specular,
                   unit_switch=cfg.unit_switch and switching)
    if cfg.normal_source == "palette" and len(stream.fragments):
        top = int(stream.fragments["index"].max())
        changes["palette_index_bits"] = max(top.bit_length(), 1)
    return cfg.replace(**changes)


def repack_stream(stream: FragmentStream, reduced: EngineConfig) -> FragmentStream:
    """``stream`` rewritten for ``reduced`` (from :func:`scene_config`)."""
    cfg, tri = stream.cfg, stream.triangles
    enabled = enabled_slots(cfg, tri["enable"])
    # Stable order: enabled slots first, in their original order.
    order = np.argsort(~enabled, axis=1, kind="stable")[:, :reduced.n_lights]
    out = np.zeros(len(tri), dtype=triangle_dtype(reduced))
    for name in ("light", "half", "diffuse_color", "specular_color", "light_vertex", "half_vertex"):
        if name in out.dtype.names:
            index = order.reshape(order.shape + (1,) * (tri[name].ndim - 2))
            out[name] = np.take_along_axis(tri[name], index, axis=1)
    count = enabled.sum(axis=1)
    out["enable"] = (1 << np.minimum(count, reduced.n_lights)) - 1
    out["power_table"] = tri["power_table"]
    out["palette"] = tri["palette"]
    palette = stream.palette
    if reduced.normal_source == "palette":
        palette = stream.palettes[:, :reduced.palette_entries]
    frags = stream.fragments
    if frags.dtype != fragment_dtype(reduced):  # the weights go with the unit of an interpolated vector
        frags = fill("fragment", np.zeros(len(frags), dtype=fragment_dtype(reduced)),
                     **{name: frags[name] for name in frags.dtype.names})
    return FragmentStream(reduced, out, frags, stream.power_tables, palette)
