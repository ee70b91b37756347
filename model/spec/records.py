"""The records of the fragment stream: the contract between model and RTL.

A rasterizer with the bump engine sends, in order, per triangle one *bump
state* record and then that triangle's fragments. The same records feed the
model's fragment stage and the RTL, so a mismatch can only be a difference in
the fragment stage, never in what was fed.

Fixed-point records hold integer codes in the formats of ``docs/numerics.md``;
float records hold the same quantities as float64 (unit vectors, colours in
[0, 1]) for the ``float`` rendering.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError

__all__ = [
    "triangle_dtype", "fragment_dtype", "float_triangle_dtype", "float_fragment_dtype",
    "FragmentStream", "FloatFragmentStream", "check_stream", "interpolates",
]


def triangle_dtype(cfg: EngineConfig) -> np.dtype:
    """Bump state of one triangle, fixed point.

    Fields
    ------
    light, half : int32 (n_lights, 3)
        L_i and H_i in bump vector space, signed ``vector_bits`` codes.
    diffuse_color, specular_color : uint16 (n_lights, 3)
        Light colour times the material's diffuse / specular colour, ``color_bits`` codes.
    k : uint32 (n_lights,)
        Spot/attenuation factor, unsigned ``k_bits`` codes with 1.0 = 2**(k_bits-1);
        codes above 1.0 saturate to 1.0.
    enable : uint16
        Bit i enables light slot i for this triangle.
    power_table : int32
        Which of the stream's power tables this triangle's shininess uses.
    palette : int32
        Which of the stream's palettes this triangle's bump map uses (palette mode).
    light_vertex, half_vertex : int32 (n_lights, 3 vertices, 3)
        Only with ``light_vector`` / ``half_vector = "interpolated"``: the
        vector at each vertex, interpolated per fragment by its ``bary`` weights
        (``light``/``half`` are then unused).
    """
    n = cfg.n_lights
    return np.dtype([
        ("light", np.int32, (n, 3)),
        ("half", np.int32, (n, 3)),
        ("diffuse_color", np.uint16, (n, 3)),
        ("specular_color", np.uint16, (n, 3)),
        ("k", np.uint32, (n,)),
        ("enable", np.uint16),
        ("power_table", np.int32),
        ("palette", np.int32),
    ] + _vertex_fields(cfg, np.int32))


def _vertex_fields(cfg, dtype):
    n = cfg.n_lights
    fields = []
    if cfg.light_vector == "interpolated":
        fields.append(("light_vertex", dtype, (n, 3, 3)))
    if cfg.half_vector == "interpolated":
        fields.append(("half_vertex", dtype, (n, 3, 3)))
    return fields


def interpolates(cfg: EngineConfig) -> bool:
    """Whether fragments carry barycentric weights (some vector is interpolated)."""
    return "interpolated" in (cfg.light_vector, cfg.half_vector)


def fragment_dtype(cfg: EngineConfig) -> np.dtype:
    """One fragment, fixed point.

    Fields
    ------
    triangle : int32
        Index of its triangle's bump state; non-decreasing along the stream.
    x, y : int32
        Pixel position (the frame buffer's, not the RTL's).
    gouraud, texel : uint16 (3,)
        Interpolated Gouraud colour and texel, ``color_bits`` codes.
    normal : int32 (3,)
        Bump normal, signed ``normal_bits`` codes (``normal_source = "direct"``).
    index : uint16
        Palette index (``normal_source = "palette"``).
    bary : uint32 (3,)
        Only when a vector is interpolated: the fragment's weights of the three
        vertices, unsigned with ``interp_frac_bits`` fraction bits, summing to
        exactly 1.0.
    """
    return np.dtype([
        ("triangle", np.int32),
        ("x", np.int32),
        ("y", np.int32),
        ("gouraud", np.uint16, (3,)),
        ("texel", np.uint16, (3,)),
        ("normal", np.int32, (3,)),
        ("index", np.uint16),
    ] + ([("bary", np.uint32, (3,))] if interpolates(cfg) else []))


def float_triangle_dtype(cfg: EngineConfig) -> np.dtype:
    """Bump state of one triangle in float64; ``shininess`` replaces the table index."""
    n = cfg.n_lights
    return np.dtype([
        ("light", np.float64, (n, 3)),
        ("half", np.float64, (n, 3)),
        ("diffuse_color", np.float64, (n, 3)),
        ("specular_color", np.float64, (n, 3)),
        ("k", np.float64, (n,)),
        ("enable", np.uint16),
        ("shininess", np.float64),
    ] + _vertex_fields(cfg, np.float64))


def float_fragment_dtype(cfg: EngineConfig) -> np.dtype:
    return np.dtype([
        ("triangle", np.int32),
        ("x", np.int32),
        ("y", np.int32),
        ("gouraud", np.float64, (3,)),
        ("texel", np.float64, (3,)),
        ("normal", np.float64, (3,)),
    ] + ([("bary", np.float64, (3,))] if interpolates(cfg) else []))


@dataclass
class FragmentStream:
    """Everything the fragment stage (model or RTL) receives for one frame.

    Attributes
    ----------
    cfg : EngineConfig
    triangles : ndarray of ``triangle_dtype(cfg)``
    fragments : ndarray of ``fragment_dtype(cfg)``, ordered by triangle
    power_tables : int64 ndarray (tables, 2**power_addr_bits)
        The power tables the triangles select; loaded into the RTL's power
        table whenever the selection changes, as a driver would.
    palette : int64 ndarray ([palettes,] 2**palette_index_bits, 3) or None
        Bump palette codes (palette mode only): one palette, or several that
        the triangles select by their ``palette`` field; reloaded into the
        RTL's palette memory when the selection changes.
    """

    cfg: EngineConfig
    triangles: np.ndarray
    fragments: np.ndarray
    power_tables: np.ndarray
    palette: np.ndarray | None = None

    @property
    def palettes(self) -> np.ndarray:
        """The palettes as one (palettes, entries, 3) array."""
        p = np.asarray(self.palette, dtype=np.int64)
        return p[None] if p.ndim == 2 else p


@dataclass
class FloatFragmentStream:
    """The float64 counterpart of :class:`FragmentStream` (no tables: exact powers)."""

    cfg: EngineConfig
    triangles: np.ndarray
    fragments: np.ndarray


def check_stream(stream: FragmentStream) -> None:
    """Reject a stream the hardware cannot take, with a one-line reason."""
    cfg, tri, frag = stream.cfg, stream.triangles, stream.fragments
    if tri.dtype != triangle_dtype(cfg) or frag.dtype != fragment_dtype(cfg):
        raise GbumpError("fragment stream: record layout does not match the configuration")
    tables = np.asarray(stream.power_tables)
    if tables.ndim != 2 or tables.shape[1] != cfg.power_entries:
        raise GbumpError(f"fragment stream: power tables must have shape (T, {cfg.power_entries}), not {tables.shape}")
    if tables.size and (tables.min() < 0 or tables.max() >= 1 << cfg.power_data_bits):
        raise GbumpError(f"fragment stream: power-table entries must fit {cfg.power_data_bits} unsigned bits")
    if len(tri) and (tri["power_table"].min() < 0 or tri["power_table"].max() >= len(tables)):
        raise GbumpError("fragment stream: a triangle selects a power table that does not exist")
    if len(frag):
        t = frag["triangle"]
        if t.min() < 0 or t.max() >= len(tri):
            raise GbumpError("fragment stream: a fragment names a triangle that does not exist")
        if np.any(np.diff(t) < 0):
            raise GbumpError("fragment stream: fragments are not ordered by triangle")
        if interpolates(cfg) and np.any(frag["bary"].astype(np.int64).sum(axis=1) != 1 << cfg.interp_frac_bits):
            raise GbumpError("fragment stream: barycentric weights must sum to exactly 1.0")
    if cfg.normal_source == "palette":
        shape = np.shape(stream.palette) if stream.palette is not None else ()
        if shape[-2:] != (cfg.palette_entries, 3) or len(shape) not in (2, 3):
            raise GbumpError(f"fragment stream: palette mode needs palettes of shape ([P,] {cfg.palette_entries}, 3), not {shape}")
        if len(frag) and frag["index"].max() >= cfg.palette_entries:
            raise GbumpError("fragment stream: a palette index is out of range")
        if len(tri) and (tri["palette"].min() < 0 or tri["palette"].max() >= len(stream.palettes)):
            raise GbumpError("fragment stream: a triangle selects a palette that does not exist")
