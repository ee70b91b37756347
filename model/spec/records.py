"""The records of the fragment stream as NumPy arrays: the contract between model and RTL.

A rasterizer with the bump engine sends, in order, per triangle one *bump
state* record and then that triangle's fragments. The same records feed the
model's fragment stage and the RTL, so a mismatch can only be a difference in
the fragment stage, never in what was fed.

Fixed-point records hold integer codes in the formats of ``docs/numerics.md``;
float records hold the same quantities as float64 (unit vectors, colours in
[0, 1]) for the ``float`` rendering.
"""

from __future__ import annotations

import numpy as np

from gbump.model.values import holder
from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.spec.record_fields import field_axes, fields_of, interpolates

__all__ = [
    "record_dtype", "fill", "triangle_dtype", "fragment_dtype", "float_triangle_dtype", "float_fragment_dtype",
    "FragmentStream", "FloatFragmentStream", "check_stream",
]


def record_dtype(kind: str, cfg: EngineConfig, form: str = "fixed") -> np.dtype:
    """The NumPy dtype of record ``kind`` (``model/spec/record_fields.py``) in ``form``
    ``"fixed"`` (integer codes) or ``"float"`` (float64 quantities).

    A light-slot field has the slot as its first axis; fields the
    configuration lacks are absent.
    """
    types = {f.name: f.dtype if form == "fixed" else f.float_dtype for f in fields_of(kind)}
    return np.dtype([(name, types[name], axes) for name, axes in field_axes(kind, cfg, form).items()])


def fill(kind: str, records: np.ndarray, **columns) -> np.ndarray:
    """Write each column into the field of that name of ``records`` (of record ``kind``),
    if the configuration's records have it; return ``records``.

    A writer computes every quantity; the fields an engine lacks (an absent
    unit's vectors and colours, the palette index in direct mode) are not kept.
    A name that is no field of ``kind`` in any configuration is an error.
    """
    known = {f.name for f in fields_of(kind)}
    unknown = sorted(set(columns) - known)
    if unknown:
        raise ValueError(f"{kind} records have no field {', '.join(unknown)}")
    for name, value in columns.items():
        if name in records.dtype.names:
            records[name] = value
    return records


def triangle_dtype(cfg: EngineConfig) -> np.dtype:
    """Bump state of one triangle, fixed point.

    Fields
    ------
    light, half : int32 (n_lights, 3)
        L_i and H_i in bump vector space, signed ``vector_bits`` codes (with the
        diffuse / specular unit, per triangle).
    light_vertex, half_vertex : int32 (n_lights, 3 vertices, 3)
        In their place with ``light_vector`` / ``half_vector = "interpolated"``:
        the vector at each vertex, interpolated per fragment by its ``bary`` weights.
    diffuse_color, specular_color : uint16 (n_lights, 3)
        The light's spot/attenuation factor k times its colour times the material's
        diffuse / specular colour, ``color_bits`` codes (with the diffuse / specular
        unit): the host folds k in, so the engine has no k of its own.
    enable : uint16
        Bit i enables light slot i for this triangle.
    power_table : int32
        Which of the stream's power tables this triangle's shininess uses (model only).
    palette : int32
        Which of the stream's palettes this triangle's bump map uses (model only).
    """
    return record_dtype("bump_state", cfg)


def fragment_dtype(cfg: EngineConfig) -> np.dtype:
    """One fragment, fixed point.

    Fields
    ------
    triangle : int32
        Index of its triangle's bump state; non-decreasing along the stream (model only).
    x, y : int32
        Pixel position (the frame buffer's; model only).
    gouraud, texel : uint16 (3,)
        Interpolated Gouraud colour and texel, ``color_bits`` codes.
    normal : int32 (3,)
        Bump normal, signed ``normal_bits`` codes (``normal_source = "direct"``).
    index : uint16
        Palette index (``normal_source = "palette"``).
    bary : uint32 (3,)
        Only when a vector in use is interpolated: the fragment's weights of the
        three vertices, unsigned with ``interp_frac_bits`` fraction bits, summing
        to exactly 1.0.
    """
    return record_dtype("fragment", cfg)


def float_triangle_dtype(cfg: EngineConfig) -> np.dtype:
    """Bump state of one triangle in float64; ``shininess`` replaces the table index."""
    return record_dtype("bump_state", cfg, "float")


def float_fragment_dtype(cfg: EngineConfig) -> np.dtype:
    """One fragment in float64, always with its normal (no palette)."""
    return record_dtype("fragment", cfg, "float")


@holder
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


@holder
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
