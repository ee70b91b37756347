"""Payload layouts of every stream in the fragment pipeline, from the record description.

Each layout is built from ``model/spec/record_fields.py``: the same fields,
widths and order (LSB first) as the model's records, the packer and
``ports.json``. The light slots of the bump state are one
``ArrayLayout(slot, n_lights)``, so a slot is ``state.lights[i]``.
"""

from __future__ import annotations

from amaranth.hdl import signed, unsigned
from amaranth.lib import data

from gbump.model.config import EngineConfig
from gbump.model.spec.record_fields import Slots, present

__all__ = [
    "record_layout", "vector_layout", "rgb_layout", "state_layout", "fragment_layout",
    "normal_fragment_layout", "op_layout", "color_layout", "palette_entry_layout",
]


def _shape(field, cfg):
    shape = (signed if field.signed else unsigned)(field.bits(cfg))
    for length in reversed(field.components):
        shape = data.ArrayLayout(shape, length)
    return shape


def record_layout(kind: str, cfg: EngineConfig) -> data.StructLayout:
    """The RTL's layout of record ``kind``: a struct of its fields, the slots an array of structs."""
    members = {}
    for item in present(kind, cfg):
        if isinstance(item, Slots):
            slot = data.StructLayout({f.name: _shape(f, cfg) for f in item.fields})
            members[item.name] = data.ArrayLayout(slot, cfg.n_lights)
        else:
            members[item.name] = _shape(item, cfg)
    return data.StructLayout(members)


def vector_layout(bits: int) -> data.ArrayLayout:
    """Three signed components x, y, z; 1.0 = 2**(bits-1)."""
    return data.ArrayLayout(signed(bits), 3)


def rgb_layout(cfg: EngineConfig) -> data.ArrayLayout:
    """Three unsigned colour codes r, g, b."""
    return data.ArrayLayout(unsigned(cfg.color_bits), 3)


def state_layout(cfg: EngineConfig) -> data.StructLayout:
    """One triangle's bump state: ``lights[i]`` holds slot i's vectors and colours (k folded in); then ``enable``.

    An interpolated vector is its three vertex vectors (``half_vertex``) in
    place of the triangle's one (``half``).
    """
    return record_layout("bump_state", cfg)


def fragment_layout(cfg: EngineConfig) -> data.StructLayout:
    """A fragment as the rasterizer sends it: a normal or a palette index, per the configuration."""
    return record_layout("fragment", cfg)


def normal_fragment_layout(cfg: EngineConfig) -> data.StructLayout:
    """A fragment with its bump normal, as the light loop takes it (after the palette, if any)."""
    return record_layout("normal_fragment", cfg)


def op_layout(cfg: EngineConfig) -> data.StructLayout:
    """One light cycle from the light loop to the blending unit.

    ``first``/``last`` bracket the light cycles of one fragment. A fragment
    without an enabled light is one cycle of black colours, which makes every
    term zero. An interpolated vector travels as its three vertex vectors,
    with the fragment's ``bary``; the blending unit interpolates it.
    """
    return record_layout("light_op", cfg)


def color_layout(cfg: EngineConfig) -> data.StructLayout:
    """The output colour, one field per channel."""
    return record_layout("color", cfg)


def palette_entry_layout(cfg: EngineConfig) -> data.StructLayout:
    """One palette entry as written through the palette's port: its ``normal``."""
    return record_layout("palette_entry", cfg)
