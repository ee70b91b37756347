"""Payload layouts of every stream in the fragment pipeline, from the configuration.

Fields are listed LSB first; ``docs/rtl.md`` shows the resulting bit maps and
``ports.json`` (written by :func:`gbump.hdl.verilog.generate_verilog`) lists
them for a harness. Fields of a unit the configuration leaves out are absent.
"""

from __future__ import annotations

from dataclasses import dataclass

from amaranth.hdl import Shape, ShapeCastable, signed, unsigned
from amaranth.lib import data

from gbump.model.config import EngineConfig

__all__ = [
    "vector_layout", "rgb_layout", "state_layout", "fragment_layout", "normal_fragment_layout",
    "op_layout", "color_layout", "Leaf", "leaf_fields",
]


def vector_layout(bits: int) -> data.ArrayLayout:
    """Three signed components x, y, z; 1.0 = 2**(bits-1)."""
    return data.ArrayLayout(signed(bits), 3)


def rgb_layout(cfg: EngineConfig) -> data.ArrayLayout:
    """Three unsigned colour codes r, g, b."""
    return data.ArrayLayout(unsigned(cfg.color_bits), 3)


def state_layout(cfg: EngineConfig) -> data.StructLayout:
    """One triangle's bump state: per light slot i its vectors, colours and k; then the enables."""
    fields = {}
    for i in range(cfg.n_lights):
        if cfg.diffuse_unit:
            fields[f"light_{i}"] = vector_layout(cfg.vector_bits)
        if cfg.specular_unit:
            fields[f"half_{i}"] = vector_layout(cfg.vector_bits)
        if cfg.diffuse_unit:
            fields[f"diffuse_color_{i}"] = rgb_layout(cfg)
        if cfg.specular_unit:
            fields[f"specular_color_{i}"] = rgb_layout(cfg)
        fields[f"k_{i}"] = unsigned(cfg.k_bits)
    fields["enable"] = unsigned(cfg.n_lights)
    return data.StructLayout(fields)


def _fragment_fields(cfg: EngineConfig, normal_source: str) -> dict:
    fields = {"gouraud": rgb_layout(cfg), "texel": rgb_layout(cfg)}
    if normal_source == "palette":
        fields["index"] = unsigned(cfg.palette_index_bits)
    else:
        fields["normal"] = vector_layout(cfg.normal_bits)
    fields["first"] = unsigned(1)
    return fields


def fragment_layout(cfg: EngineConfig) -> data.StructLayout:
    """A fragment as the rasterizer sends it: a normal or a palette index, per the configuration."""
    return data.StructLayout(_fragment_fields(cfg, cfg.normal_source))


def normal_fragment_layout(cfg: EngineConfig) -> data.StructLayout:
    """A fragment with its bump normal, as the light loop takes it (after the palette, if any)."""
    return data.StructLayout(_fragment_fields(cfg, "direct"))


def op_layout(cfg: EngineConfig) -> data.StructLayout:
    """One light cycle from the light loop to the blending unit.

    ``first``/``last`` bracket the light cycles of one fragment. A fragment
    without an enabled light is one cycle with ``k = 0``, which makes every
    term zero.
    """
    fields = {
        "first": unsigned(1),
        "last": unsigned(1),
        "k": unsigned(cfg.k_bits),
        "normal": vector_layout(cfg.normal_bits),
        "gouraud": rgb_layout(cfg),
        "texel": rgb_layout(cfg),
    }
    if cfg.diffuse_unit:
        fields["light"] = vector_layout(cfg.vector_bits)
        fields["diffuse_color"] = rgb_layout(cfg)
    if cfg.specular_unit:
        fields["half"] = vector_layout(cfg.vector_bits)
        fields["specular_color"] = rgb_layout(cfg)
    return data.StructLayout(fields)


def color_layout(cfg: EngineConfig) -> data.StructLayout:
    """The output colour, one field per channel."""
    return data.StructLayout({name: unsigned(cfg.color_bits) for name in ("r", "g", "b")})


@dataclass(frozen=True)
class Leaf:
    """One scalar field of a payload: ``name`` like ``light_0[2]``, bit ``offset`` from the LSB."""

    name: str
    offset: int
    width: int
    signed: bool


def leaf_fields(shape, prefix: str = "", offset: int = 0) -> list[Leaf]:
    """Every scalar field of a (nested) layout, in bit order."""
    if isinstance(shape, data.StructLayout):
        leaves = []
        for name, field in shape:
            leaves += leaf_fields(field.shape, f"{prefix}{name}", offset + field.offset)
        return leaves
    if isinstance(shape, data.ArrayLayout):
        elem = Shape.cast(shape.elem_shape).width
        leaves = []
        for i in range(shape.length):
            leaves += leaf_fields(shape.elem_shape, f"{prefix}[{i}]", offset + i * elem)
        return leaves
    if isinstance(shape, ShapeCastable):
        shape = shape.as_shape()
    shape = Shape.cast(shape)
    return [Leaf(prefix, offset, shape.width, shape.signed)]
