"""Per-unit vectors: the light loop and the blending unit alone, for a chip team's unit-level tests.

``units/light_loop/``: ``frag.hex`` (fragments as the light loop takes them:
the normal in place of the palette index), ``state.hex``, ``ops.hex`` (every
light cycle the loop must issue, in order: per fragment one op per enabled
light slot, lowest first, or one op with ``k = 0`` when none is enabled);
``units/blend/``: ``ops.hex``, ``loads.hex`` (bits 0–31 the op before which
power table bits 32–63 is written, while the unit is idle, as at the top),
``power.hex``, ``expected.hex`` (one colour per fragment). Each folder has
the unit's Verilog and a ``ports.json`` with every payload's bit map.

The ops are derived from the stream by the specification's own enable rule
(``light_enables`` after ``passes_unlit``: the unperturbed skip and the
fragments that switch every unit off), whole-array.
"""

from __future__ import annotations

import json

import numpy as np
from amaranth.back import verilog
from amaranth.hdl import Shape
from amaranth.lib import data, wiring

from gbump.hdl.blend import BlendingUnit
from gbump.hdl.light_loop import LightLoop
from gbump.model.spec.fragment import fetch_normals, light_enables, passes_unlit
from gbump.model.spec.packing import pack
from gbump.model.spec.record_fields import field_axes, leaves, record_width
from gbump.model.spec.records import FragmentStream

from gbump.testbench.export.hexfiles import hex_lines

__all__ = ["UNIT_RECORDS", "light_ops", "unit_files", "unit_ports"]

# The record (model/spec/record_fields.py) each stream of the light loop and the blending unit carries.
UNIT_RECORDS = {"state": "bump_state", "frag": "normal_fragment", "ops": "light_op", "color": "color"}


def light_ops(stream: FragmentStream) -> tuple[np.ndarray, dict]:
    """(fragment of each op, the ``light_op`` records by field name): every light cycle, in order."""
    cfg = stream.cfg
    frags, tris = stream.fragments, stream.triangles
    t = frags["triangle"].astype(np.intp)
    normals = _normals(stream)
    enabled = light_enables(cfg, tris["enable"][t], passes_unlit(cfg, frags, normals))
    lit_frag, lit_slot = np.nonzero(enabled)
    dark = np.flatnonzero(~enabled.any(axis=1))
    frag_of = np.concatenate([lit_frag, dark])
    slot = np.concatenate([lit_slot, np.zeros(len(dark), np.intp)])
    order = np.lexsort((slot, frag_of))
    frag_of, slot, has_light = frag_of[order], slot[order], np.concatenate([np.ones(len(lit_frag), bool),
                                                                            np.zeros(len(dark), bool)])[order]
    first = np.ones(len(frag_of), bool)
    first[1:] = frag_of[1:] != frag_of[:-1]
    last = np.ones(len(frag_of), bool)
    last[:-1] = frag_of[1:] != frag_of[:-1]
    tri = tris[t[frag_of]]
    per_op = {"first": first, "last": last, "normal": normals[frag_of],
              "gouraud": frags["gouraud"][frag_of], "texel": frags["texel"][frag_of]}
    for name in set(field_axes("light_op", cfg)) - set(per_op):
        per_fragment = name in frags.dtype.names   # the weights and the units' off bits
        per_op[name] = frags[name][frag_of] if per_fragment else tri[name][np.arange(len(slot)), slot]
    for name in ("diffuse_color", "specular_color"):
        if name in per_op:   # the op of a fragment without a light has black colours
            per_op[name] = np.where(has_light[:, None], per_op[name], 0)
    return frag_of, per_op


def unit_ports(component: wiring.Component) -> list:
    """The unit's ports as its Verilog names them, payloads with their bit maps (as ``ports.json``)."""
    ports = [{"name": "clk", "direction": "input", "width": 1}, {"name": "rst", "direction": "input", "width": 1}]
    for path, member in component.signature.members.flatten():
        if member.is_port:
            entry = {"name": "__".join(map(str, path)), "direction": "input" if member.flow == wiring.In else "output",
                     "width": Shape.cast(member.shape).width}
            if isinstance(member.shape, data.Layout):
                kind = UNIT_RECORDS[path[0]]
                entry["record"] = kind
                entry["fields"] = [leaf.to_json() for leaf in leaves(kind, component.cfg)]
            ports.append(entry)
    return ports


def _unit(component, name: str, files: dict) -> dict:
    text = verilog.convert(component, name=name, emit_src=False, strip_internal_attrs=True)
    files[f"{name}.v"] = text.encode()
    files["ports.json"] = (json.dumps({"module": name, "ports": unit_ports(component)}, indent=2) + "\n").encode()
    return files


def unit_files(stream: FragmentStream, plan, packed, expected_words, color_width: int) -> dict:
    """``{relative path: bytes}`` of both units' folders."""
    cfg = stream.cfg
    frag_of, ops = light_ops(stream)
    op_width = record_width("light_op", cfg)
    op_words = pack("light_op", cfg, ops)
    normal_words = pack("normal_fragment", cfg, stream.fragments, end=plan.end, normal=_normals(stream))
    loop = _unit(LightLoop(cfg), "gbump_light_loop", {
        "frag.hex": hex_lines(normal_words, record_width("normal_fragment", cfg)),
        "state.hex": hex_lines(packed.state, record_width("bump_state", cfg)),
        "ops.hex": hex_lines(op_words, op_width),
    })
    blend = {"ops.hex": hex_lines(op_words, op_width), "expected.hex": hex_lines(expected_words, color_width)}
    if cfg.specular_unit:
        # A load before fragment f comes before that fragment's first op.
        op_at = np.searchsorted(frag_of, plan.load_at[plan.load_power >= 0])
        table = plan.load_power[plan.load_power >= 0]
        blend["loads.hex"] = hex_lines(np.stack([op_at, table], axis=1).astype(np.uint32), 64)
        blend["power.hex"] = hex_lines(packed.power.reshape(-1, packed.power.shape[-1]), cfg.power_data_bits)
    blend = _unit(BlendingUnit(cfg), "gbump_blend", blend)
    return {**{f"units/light_loop/{k}": v for k, v in loop.items()}, **{f"units/blend/{k}": v for k, v in blend.items()}}


def _normals(stream: FragmentStream) -> np.ndarray:
    """Each fragment's normal as the light loop receives it (the palette's entry in palette mode)."""
    frags = stream.fragments
    palette_of = stream.triangles["palette"][frags["triangle"]] if stream.cfg.normal_source == "palette" else None
    return fetch_normals(stream.cfg, frags, stream.palette, palette_of)
