"""The engine configuration: every bit width and feature flag, in one place.

:class:`EngineConfig` is read by the golden model, the RTL generator, the
testbenches and the gate counter. Nothing else in the project carries a width.
``docs/numerics.md`` explains what each width means for the arithmetic.
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import field
from pathlib import Path

from gbump.model.errors import ConfigError
from gbump.model.files import input_file, write_text
from gbump.model.toml_cache import parse_toml
from gbump.model.values import value

__all__ = ["EngineConfig", "UNITS", "VECTOR_OF", "REMOVED_FIELDS", "require_config", "NORMAL_SOURCES", "PIPELINE_ORDERS",
           "VECTOR_MODES", "POWER_INTERPS", "POWER_ADDRESSINGS"]

NORMAL_SOURCES = ("palette", "direct")
PIPELINE_ORDERS = ("diffuse-texture-specular", "texture-blend")
VECTOR_MODES = ("constant", "interpolated")
POWER_INTERPS = ("nearest", "linear")
POWER_ADDRESSINGS = ("linear", "log")


def _int(lo, hi, doc):
    return field(default=None, metadata={"kind": "int", "range": (lo, hi), "doc": doc})


def _bool(doc):
    return field(default=None, metadata={"kind": "bool", "doc": doc})


def _choice(choices, doc):
    return field(default=None, metadata={"kind": "choice", "choices": choices, "doc": doc})


# Fields of older configuration files that no longer exist, and why: a file that sets one is refused
# by name rather than as an unknown key.
REMOVED_FIELDS = {
    "k_bits": "the host folds each light's spot/attenuation factor k into the slot's colours, "
              "so the engine holds no k",
}

# The two blending units of section 4, in pipeline order; ``<unit>_unit`` says which an engine has.
UNITS = ("diffuse", "specular")
# The vector each unit dots with the normal, and the field that gives each vector's width.
VECTOR_OF = {"diffuse": "light", "specular": "half"}
_WIDTH_FIELDS = {"light": "light_bits", "half": "vector_bits"}

_DEFAULTS = {
    "n_lights": 4,
    "normal_source": "palette",
    "palette_index_bits": 8,
    "normal_bits": 14,
    "vector_bits": 14,
    "light_bits": 11,
    "intensity_frac_bits": 9,
    "power_addr_bits": 8,
    "power_data_bits": 10,
    "power_interp": "linear",
    "power_addressing": "linear",
    "power_weight_bits": 7,
    "color_bits": 8,
    "diffuse_unit": True,
    "specular_unit": True,
    "pipeline_order": "diffuse-texture-specular",
    "skip_unperturbed": False,
    "unit_switch": False,
    "half_vector": "constant",
    "light_vector": "constant",
    "interp_frac_bits": 16,
    "subpixel_bits": 4,
    "depth_bits": 24,
    "color_dda_frac_bits": 12,
}


@value
class EngineConfig:
    """Widths and feature flags of one Gouraud bump-mapping engine.

    Every field has a default (the paper's engine with 4 light slots, a
    256-entry palette and a 256-entry power table); pass only what differs.
    A value out of range raises :class:`ConfigError` (a ``ValueError``)
    naming the field, its allowed range and the value given.
    """

    n_lights: int = _int(1, 8, "bump-light slots in the light-loop controller")
    normal_source: str = _choice(NORMAL_SOURCES, "bump normals from a palette (8-bit index) or direct per fragment")
    palette_index_bits: int = _int(1, 8, "palette index width; the palette holds 2**bits normals")
    normal_bits: int = _int(4, 18, "bump-normal component width, signed, 1.0 = 2**(bits-1) - 1")
    vector_bits: int = _int(4, 18, "half vector H component width, signed, 1.0 = 2**(bits-1) - 1")
    light_bits: int = _int(4, 18, "light vector L component width, signed, 1.0 = 2**(bits-1) - 1 (its error, "
                                  "unlike H's, is not multiplied by the shininess)")
    intensity_frac_bits: int = _int(4, 16, "fraction bits of the diffuse/specular intensities (U1.f)")
    power_addr_bits: int = _int(2, 12, "power-table address width; 2**bits entries")
    power_data_bits: int = _int(2, 17, "power-table entry width, unsigned, 1.0 = 2**(bits-1)")
    power_interp: str = _choice(POWER_INTERPS, "power-table read: the nearest entry, or linear between two adjacent ones")
    power_addressing: str = _choice(POWER_ADDRESSINGS, "power-table address: linear in B·H, or log (octaves of 1 - B·H)")
    power_weight_bits: int = _int(1, 12, "fraction bits of the interpolation weight (power_interp = linear)")
    color_bits: int = _int(4, 12, "colour channel width, unsigned, 1.0 = 2**bits - 1")
    diffuse_unit: bool = _bool("elaborate the diffuse blending unit")
    specular_unit: bool = _bool("elaborate the specular blending unit and power table")
    pipeline_order: str = _choice(PIPELINE_ORDERS, "the paper's split order, or the classic texture-modulates-all order")
    skip_unperturbed: bool = _bool("leave fragments with the unperturbed normal (0,0,1) unblended (section 5.4.2)")
    unit_switch: bool = _bool("per-fragment switch-off of each blending unit, two bits of the colour fragment (4.2)")
    half_vector: str = _choice(VECTOR_MODES, "H per triangle (the paper) or interpolated per fragment (future work)")
    light_vector: str = _choice(VECTOR_MODES, "L per triangle (the paper) or interpolated per fragment (future work)")
    interp_frac_bits: int = _int(8, 24, "fraction bits of the interpolation weights for interpolated vectors")
    subpixel_bits: int = _int(0, 8, "rasterizer sub-pixel precision of vertex positions")
    depth_bits: int = _int(16, 32, "depth buffer width, unsigned")
    color_dda_frac_bits: int = _int(4, 20, "fraction bits of the Gouraud colour DDA")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is None:
                object.__setattr__(self, f.name, _DEFAULTS[f.name])
            else:
                _check_field(f, value)
        self._check_relations()

    def _check_relations(self):
        for unit in self.units:
            if self.intensity_frac_bits > self.dot_frac_bits_of(unit):
                vector = _WIDTH_FIELDS[VECTOR_OF[unit]]
                raise ConfigError(
                    f"EngineConfig.intensity_frac_bits must be at most normal_bits + {vector} - 2 "
                    f"= {self.dot_frac_bits_of(unit)}, not {self.intensity_frac_bits}")
        if self.power_data_bits - 1 > self.intensity_frac_bits:
            raise ConfigError(
                f"EngineConfig.power_data_bits must be at most intensity_frac_bits + 1 "
                f"= {self.intensity_frac_bits + 1}, not {self.power_data_bits}")
        if self.power_addressing == "log" and self.power_octaves - 1 > self.dot_frac_bits:
            raise ConfigError(
                f"EngineConfig.power_addressing = 'log' needs normal_bits + vector_bits - 2 = {self.dot_frac_bits} "
                f"to be at least the {self.power_octaves - 1} octaves above the last one")
        if not (self.diffuse_unit or self.specular_unit):
            raise ConfigError("EngineConfig needs at least one of diffuse_unit and specular_unit to be true")

    @property
    def units(self) -> tuple[str, ...]:
        """The blending units the engine has, of :data:`UNITS`, in pipeline order."""
        return tuple(unit for unit in UNITS if getattr(self, f"{unit}_unit"))

    # Derived widths: computed here once, so that no other file derives them.
    @property
    def normal_one(self) -> int:
        """``2**(normal_bits-1)``: one more than the code of 1.0, the bound of a component's codes."""
        return 1 << (self.normal_bits - 1)

    def vector_bits_of(self, vector: str) -> int:
        """Component width of the vector ``"light"`` (L, ``light_bits``) or ``"half"`` (H, ``vector_bits``)."""
        return getattr(self, _WIDTH_FIELDS[vector])

    def vector_one_of(self, vector: str) -> int:
        """``2**(bits-1)`` of the vector's width: one more than the code of 1.0."""
        return 1 << (self.vector_bits_of(vector) - 1)

    def dot_frac_bits_of(self, unit: str) -> int:
        """Fraction bits of the unit's raw dot product, B·L (diffuse) or B·H (specular)."""
        return self.normal_bits + self.vector_bits_of(VECTOR_OF[unit]) - 2

    def dot_bits_of(self, unit: str) -> int:
        """Signed width that holds any raw dot product of the unit's three component products."""
        return self.normal_bits + self.vector_bits_of(VECTOR_OF[unit]) + 1

    @property
    def dot_frac_bits(self) -> int:
        """Fraction bits of the raw B·H, which the power table's address is made from."""
        return self.dot_frac_bits_of("specular")

    @property
    def intensity_one(self) -> int:
        return 1 << self.intensity_frac_bits

    @property
    def intensity_bits(self) -> int:
        """Unsigned width of an intensity U1.f (1.0 is representable)."""
        return self.intensity_frac_bits + 1

    @property
    def power_entries(self) -> int:
        return 1 << self.power_addr_bits

    @property
    def power_weight_frac(self) -> int:
        """Fraction bits of a power-table address: the interpolation weight's, 0 for the nearest entry."""
        return self.power_weight_bits if self.power_interp == "linear" else 0

    @property
    def power_octave_bits(self) -> int:
        """Log addressing: address bits that count octaves of 1 - B·H (the rest count steps inside one)."""
        return min(3, self.power_addr_bits - 1)

    @property
    def power_octaves(self) -> int:
        return 1 << self.power_octave_bits

    @property
    def power_mantissa_bits(self) -> int:
        """Log addressing: address bits of the step inside an octave."""
        return self.power_addr_bits - self.power_octave_bits

    @property
    def power_one(self) -> int:
        return 1 << (self.power_data_bits - 1)

    @property
    def color_max(self) -> int:
        return (1 << self.color_bits) - 1

    @property
    def palette_entries(self) -> int:
        return 1 << self.palette_index_bits

    @property
    def term_bits(self) -> int:
        """Unsigned width of one light's contribution (intensity × colour), before accumulation."""
        return self.intensity_bits + self.color_bits

    @property
    def accum_bits(self) -> int:
        """Unsigned accumulator width: n_lights terms can never wrap it."""
        return self.term_bits + (self.n_lights - 1).bit_length()

    # Files.
    def to_toml(self) -> str:
        lines = ["# gbump engine configuration (see docs/numerics.md)", "[engine]"]
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool):
                text = "true" if value else "false"
            elif isinstance(value, str):
                text = f'"{value}"'
            else:
                text = str(value)
            lines.append(f"{f.name} = {text:<28} # {f.metadata['doc']}")
        return "\n".join(lines) + "\n"

    def save(self, path) -> None:
        write_text(path, self.to_toml())

    @classmethod
    def from_toml(cls, text: str, source: str = "<string>") -> "EngineConfig":
        data = parse_toml(text, source, ConfigError)
        if isinstance(data.get("engine"), dict):
            extra = [key for key in data if key != "engine"]
            if extra:
                raise ConfigError(f"{source}: unknown key '{extra[0]}' beside the [engine] table "
                                  "(a configuration file holds [engine] alone, or its keys at the top)")
            data = data["engine"]
        known = {f.name: f for f in dataclasses.fields(cls)}
        for key, value in data.items():
            if key in REMOVED_FIELDS:
                raise ConfigError(f"{source}: key '{key}' is no longer a configuration field: "
                                  f"{REMOVED_FIELDS[key]}; delete the line")
            if key not in known:
                raise ConfigError(f"{source}: unknown key '{key}' (known keys: {', '.join(known)})")
            try:
                _check_field(known[key], value)
            except ConfigError as e:
                raise ConfigError(f"{source}: key '{key}': {e.detail}") from None
        try:
            return cls(**data)
        except ConfigError as e:
            raise ConfigError(f"{source}: {e}") from None

    @classmethod
    def load(cls, path) -> "EngineConfig":
        path = input_file(path, "configuration file", ConfigError)
        try:
            text = path.read_text()
        except OSError as e:
            raise ConfigError(f"{path}: cannot read configuration: {e.strerror}") from None
        return cls.from_toml(text, str(path))

    def replace(self, **changes) -> "EngineConfig":
        return dataclasses.replace(self, **changes)

    def digest(self) -> str:
        """A short stable hash of every field, for build and result caches."""
        return hashlib.sha256(self.to_toml().encode()).hexdigest()[:16]

    @classmethod
    def field_docs(cls) -> dict[str, str]:
        return {f.name: f.metadata["doc"] for f in dataclasses.fields(cls)}


def require_config(cfg, owner: str) -> EngineConfig:
    """``cfg``, if it is an :class:`EngineConfig` (every one of them builds); else a ``TypeError``
    naming ``owner``, the block or engine that was given it."""
    if not isinstance(cfg, EngineConfig):
        raise TypeError(f"{owner} needs an EngineConfig, not {cfg!r}")
    return cfg


class _FieldError(ConfigError):
    def __init__(self, name, detail):
        self.detail = detail
        super().__init__(f"EngineConfig.{name} {detail}")


def _check_field(f, value):
    meta = f.metadata
    if meta["kind"] == "int":
        lo, hi = meta["range"]
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise _FieldError(f.name, f"must be an integer between {lo} and {hi}, not {value!r}")
    elif meta["kind"] == "bool":
        if not isinstance(value, bool):
            raise _FieldError(f.name, f"must be true or false, not {value!r}")
    else:
        choices = meta["choices"]
        if value not in choices:
            raise _FieldError(f.name, f"must be one of {', '.join(repr(c) for c in choices)}, not {value!r}")
