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
    "VECTOR_OF", "vector_layout", "vertex_vectors_layout", "weights_layout", "rgb_layout",
    "unit_vectors", "interpolated_vectors", "vector_field", "state_layout", "fragment_layout",
    "normal_fragment_layout", "op_layout", "color_layout", "Leaf", "leaf_fields",
]

# Each blending unit and the vector of the bump state it dots with the normal.
VECTOR_OF = {"diffuse": "light", "specular": "half"}


def vector_layout(bits: int) -> data.ArrayLayout:
    """Three signed components x, y, z; 1.0 = 2**(bits-1)."""
    return data.ArrayLayout(signed(bits), 3)


def vertex_vectors_layout(bits: int) -> data.ArrayLayout:
    """One vector at each of the triangle's three vertices: ``[vertex][component]``."""
    return data.ArrayLayout(vector_layout(bits), 3)


def weights_layout(cfg: EngineConfig) -> data.ArrayLayout:
    """The three barycentric weights, unsigned U1.ifb: a weight of exactly 1.0 must fit."""
    return data.ArrayLayout(unsigned(cfg.interp_frac_bits + 1), 3)


def unit_vectors(cfg: EngineConfig) -> list[str]:
    """The vectors the configuration's blending units use: ``light`` (diffuse), ``half`` (specular)."""
    return [vector for unit, vector in VECTOR_OF.items() if getattr(cfg, f"{unit}_unit")]


def interpolated_vectors(cfg: EngineConfig) -> list[str]:
    """The vectors of :func:`unit_vectors` that are interpolated per fragment.

    A vector whose unit is absent is not interpolated: an engine without the
    diffuse unit carries neither ``light_vertex`` nor, for it, ``bary``.
    """
    return [vector for vector in unit_vectors(cfg) if getattr(cfg, f"{vector}_vector") == "interpolated"]


def vector_field(cfg: EngineConfig, vector: str) -> str:
    """The field that carries ``vector`` in the bump state and the ops: ``half`` or ``half_vertex``."""
    return f"{vector}_vertex" if vector in interpolated_vectors(cfg) else vector


def _vector_shape(cfg: EngineConfig, vector: str):
    if vector in interpolated_vectors(cfg):
        return vertex_vectors_layout(cfg.vector_bits)
    return vector_layout(cfg.vector_bits)


def rgb_layout(cfg: EngineConfig) -> data.ArrayLayout:
    """Three unsigned colour codes r, g, b."""
    return data.ArrayLayout(unsigned(cfg.color_bits), 3)


def state_layout(cfg: EngineConfig) -> data.StructLayout:
    """One triangle's bump state: per light slot i its vectors, colours and k; then the enables.

    An interpolated vector is its three vertex vectors (``half_vertex_i``) in
    place of the triangle's one (``half_i``).
    """
    fields = {}
    for i in range(cfg.n_lights):
        for vector in unit_vectors(cfg):
            fields[f"{vector_field(cfg, vector)}_{i}"] = _vector_shape(cfg, vector)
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
    if interpolated_vectors(cfg):
        fields["bary"] = weights_layout(cfg)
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
    term zero. An interpolated vector travels as its three vertex vectors,
    with the fragment's ``bary``; the blending unit interpolates it.
    """
    fields = {
        "first": unsigned(1),
        "last": unsigned(1),
        "k": unsigned(cfg.k_bits),
        "normal": vector_layout(cfg.normal_bits),
        "gouraud": rgb_layout(cfg),
        "texel": rgb_layout(cfg),
    }
    for unit, vector in VECTOR_OF.items():
        if getattr(cfg, f"{unit}_unit"):
            fields[vector_field(cfg, vector)] = _vector_shape(cfg, vector)
            fields[f"{unit}_color"] = rgb_layout(cfg)
    if interpolated_vectors(cfg):
        fields["bary"] = weights_layout(cfg)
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
