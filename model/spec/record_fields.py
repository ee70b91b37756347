"""The one description of every record of the fragment stream.

Each record is a list of fields, LSB first: name, signedness, width (a
function of :class:`EngineConfig`), components, and the configurations that
have it. The light-slot fields of the bump state form one group repeated
per slot. Everything else is derived from this file:

- the NumPy dtypes of the model (:mod:`gbump.model.spec.records`), which also
  hold the fields only the model sees (``triangle``, ``x``, ``y``,
  ``power_table``, ``palette``, ``shininess``: fields without a width);
- the Amaranth layouts of the RTL (``hdl/layouts.py``), the slots as an
  ``ArrayLayout`` of the slot's struct;
- the payload bit maps of ``ports.json`` (:func:`leaves`);
- the packer and unpacker of payload words (:mod:`gbump.model.spec.packing`).

Adding a field is one line in one of the tuples below.

The records (``RECORDS``):

``bump_state``
    one triangle's state: per light slot its vectors and its colours (k folded in); the enables.
``fragment``
    a fragment as the rasterizer sends it (a palette index or a normal); with
    ``unit_switch``, its colour fragment's bits that turn each unit off.
``normal_fragment``
    the same after the palette: always the normal (the float records also
    carry the normal, never an index).
``light_op``
    one light cycle from the light loop to the blending unit.
``color``
    the output colour.
``palette_entry``, ``power_entry``
    one entry of the palette / power table, as written through their ports.
``table_load``, ``pixel``
    the vector files' records: a table load before a fragment, a fragment's pixel.
"""

from __future__ import annotations

import functools
from typing import Callable

from gbump.model.config import VECTOR_OF, EngineConfig
from gbump.model.values import value

__all__ = [
    "Field", "Slots", "Record", "Leaf", "RECORDS",
    "unit_vectors", "interpolated_vectors", "interpolates", "record", "present", "fields_of", "field_axes", "leaves", "record_width",
]


def unit_vectors(cfg: EngineConfig) -> list[str]:
    """The vectors the configuration's blending units use: ``light`` (diffuse), ``half`` (specular)."""
    return [VECTOR_OF[unit] for unit in cfg.units]


def interpolated_vectors(cfg: EngineConfig) -> list[str]:
    """The vectors of :func:`unit_vectors` that are interpolated per fragment.

    A vector whose unit is absent is not interpolated: an engine without the
    diffuse unit carries neither ``light_vertex`` nor, for it, ``bary``.
    """
    return [vector for vector in unit_vectors(cfg) if getattr(cfg, f"{vector}_vector") == "interpolated"]


def interpolates(cfg: EngineConfig) -> bool:
    """Whether fragments carry barycentric weights: some vector in use is interpolated."""
    return bool(interpolated_vectors(cfg))


@value
class Field:
    """One field of a record.

    Attributes
    ----------
    name : str
    bits : callable (cfg -> int) or None
        The width of each component in the RTL; None for a field only the model sees.
    signed : bool
    components : tuple
        The axes below the record (and the slot): ``(3,)`` for a vector, ``(3, 3)``
        for one vector per vertex (``[vertex][component]``), ``()`` for a scalar.
    dtype, float_dtype : str or None
        The NumPy type in the fixed-point / float64 records; None: not in those records.
    when : callable (cfg -> bool)
        The configurations that have the field.
    """

    name: str
    bits: Callable[[EngineConfig], int] | None
    signed: bool = False
    components: tuple = ()
    dtype: str | None = None
    float_dtype: str | None = None
    when: Callable[[EngineConfig], bool] = lambda cfg: True

    @property
    def rtl(self) -> bool:
        """The RTL carries the field (it has a width)."""
        return self.bits is not None


@value
class Slots:
    """Fields repeated for each of the ``n_lights`` light slots, slot by slot."""

    name: str
    fields: tuple


@value
class Record:
    """A record: ``items`` (fields and slot groups), LSB first.

    ``with_normals``: the record carries the bump normal itself (after the
    palette), so a field's presence is that of the direct-normal configuration.
    """

    name: str
    items: tuple
    with_normals: bool = False


def _uses(unit):
    return lambda cfg: unit in cfg.units


def _vector(vector, interpolated):
    return lambda cfg: (vector in unit_vectors(cfg)) and ((vector in interpolated_vectors(cfg)) == interpolated)


def _vectors(vector):
    """The slot's vector ``vector``: one per triangle, or one per vertex when interpolated."""
    return (
        Field(vector, lambda cfg: cfg.vector_bits_of(vector), True, (3,), "i4", "f8", _vector(vector, False)),
        Field(f"{vector}_vertex", lambda cfg: cfg.vector_bits_of(vector), True, (3, 3), "i4", "f8",
              _vector(vector, True)),
    )


def _rgb(name, when=lambda cfg: True):
    return Field(name, lambda cfg: cfg.color_bits, False, (3,), "u2", "f8", when)


LIGHT, LIGHT_VERTEX = _vectors("light")
HALF, HALF_VERTEX = _vectors("half")
DIFFUSE_COLOR = _rgb("diffuse_color", _uses("diffuse"))
SPECULAR_COLOR = _rgb("specular_color", _uses("specular"))
GOURAUD = _rgb("gouraud")
TEXEL = _rgb("texel")
NORMAL = Field("normal", lambda cfg: cfg.normal_bits, True, (3,), "i4", "f8", lambda cfg: cfg.normal_source == "direct")
BARY = Field("bary", lambda cfg: cfg.interp_frac_bits + 1, False, (3,), "u4", "f8", interpolates)
FIRST = Field("first", lambda cfg: 1)
# The fragment that ends its triangle: with its last light cycle the engine takes the bump state.
END = Field("end", lambda cfg: 1)


def _switch(unit):
    """The colour fragment's bit that turns ``unit`` off for the fragment (section 4.2)."""
    return Field(f"{unit}_off", lambda cfg: 1, False, (), "u1", "u1", lambda cfg: cfg.unit_switch and _uses(unit)(cfg))


DIFFUSE_OFF, SPECULAR_OFF = _switch("diffuse"), _switch("specular")


RECORDS = {record.name: record for record in (
    Record("bump_state", (
        Slots("lights", (LIGHT, LIGHT_VERTEX, HALF, HALF_VERTEX, DIFFUSE_COLOR, SPECULAR_COLOR)),
        Field("enable", lambda cfg: cfg.n_lights, False, (), "u2", "u2"),
        Field("power_table", None, dtype="i4"),
        Field("palette", None, dtype="i4"),
        Field("shininess", None, float_dtype="f8"),
    )),
    Record("fragment", (
        Field("triangle", None, dtype="i4", float_dtype="i4"),
        Field("x", None, dtype="i4", float_dtype="i4"),
        Field("y", None, dtype="i4", float_dtype="i4"),
        GOURAUD,
        TEXEL,
        DIFFUSE_OFF, SPECULAR_OFF,
        NORMAL,
        Field("index", lambda cfg: cfg.palette_index_bits, False, (), "u2", None,
              lambda cfg: cfg.normal_source == "palette"),
        BARY,
        END,
    )),
    Record("light_op", (
        FIRST,
        Field("last", lambda cfg: 1),
        NORMAL,
        GOURAUD,
        TEXEL,
        DIFFUSE_OFF, SPECULAR_OFF,
        LIGHT, LIGHT_VERTEX, DIFFUSE_COLOR,
        HALF, HALF_VERTEX, SPECULAR_COLOR,
        BARY,
    ), with_normals=True),
    Record("color", tuple(Field(c, lambda cfg: cfg.color_bits) for c in "rgb")),
    Record("palette_entry", (NORMAL,), with_normals=True),
    Record("power_entry", (Field("entry", lambda cfg: cfg.power_data_bits),)),
    # The vector files' own records (``gbump vectors``): a table load of the drive plan
    # (``0xffff``: the table keeps its contents), and a fragment's pixel.
    Record("table_load", (Field("at", lambda cfg: 32), Field("power", lambda cfg: 16),
                          Field("palette", lambda cfg: 16))),
    Record("pixel", (Field("x", lambda cfg: 16), Field("y", lambda cfg: 16))),
)}
# After the palette: the fragment's fields, with the normal in place of the index.
RECORDS["normal_fragment"] = Record("normal_fragment", RECORDS["fragment"].items, with_normals=True)


def record(kind: str) -> Record:
    try:
        return RECORDS[kind]
    except KeyError:
        raise ValueError(f"no record '{kind}' (records: {', '.join(RECORDS)})") from None


def fields_of(kind: str) -> list[Field]:
    """Every field of record ``kind`` in any configuration, slot fields included."""
    return [f for item in record(kind).items for f in (item.fields if isinstance(item, Slots) else (item,))]


def field_axes(kind: str, cfg: EngineConfig, form: str = "rtl") -> dict[str, tuple]:
    """Each present field of record ``kind`` and its axes below the record: the slot, then the components."""
    axes = {}
    for item in present(kind, cfg, form):
        fields, slots = (item.fields, (cfg.n_lights,)) if isinstance(item, Slots) else ((item,), ())
        axes.update({f.name: slots + f.components for f in fields})
    return axes


def present(kind: str, cfg: EngineConfig, form: str = "rtl") -> list:
    """The items of record ``kind`` that ``cfg`` has, in order; a slot group keeps its present fields.

    ``form`` is ``"rtl"`` (the payload), ``"fixed"`` or ``"float"`` (the model's records;
    float records carry the normal, never a palette index).
    """
    rec = record(kind)
    if rec.with_normals or form == "float":
        cfg = cfg.replace(normal_source="direct")

    def keep(f):
        has = {"rtl": f.rtl, "fixed": f.dtype is not None, "float": f.float_dtype is not None}[form]
        return has and f.when(cfg)

    items = []
    for item in rec.items:
        if isinstance(item, Slots):
            fields = tuple(f for f in item.fields if keep(f))
            if fields:
                items.append(Slots(item.name, fields))
        elif keep(item):
            items.append(item)
    return items


@value
class Leaf:
    """One scalar of a payload: bit ``offset`` from the LSB, ``width``, signedness.

    ``name`` is its path in the RTL's layout (``lights[0].half_vertex[2][1]``);
    ``field`` and ``index`` locate it in the model's records: ``records[field][:, *index]``
    (slot first, then the components).
    """

    name: str
    offset: int
    width: int
    signed: bool
    field: str
    index: tuple

    def to_json(self) -> dict:
        return {"name": self.name, "offset": self.offset, "width": self.width, "signed": self.signed}


def _component_indices(components):
    indices = [()]
    for length in components:
        indices = [index + (i,) for index in indices for i in range(length)]
    return indices


@functools.lru_cache(maxsize=256)
def leaves(kind: str, cfg: EngineConfig) -> tuple[Leaf, ...]:
    """Every scalar of record ``kind``'s payload, in bit order (LSB first)."""
    out, offset = [], 0

    def add(f, prefix, slot):
        nonlocal offset
        width = f.bits(cfg)
        for index in _component_indices(f.components):
            name = prefix + f.name + "".join(f"[{i}]" for i in index)
            out.append(Leaf(name, offset, width, f.signed, f.name, slot + index))
            offset += width

    for item in present(kind, cfg):
        if isinstance(item, Slots):
            for slot in range(cfg.n_lights):
                for f in item.fields:
                    add(f, f"{item.name}[{slot}].", (slot,))
        else:
            add(item, "", ())
    return tuple(out)


def record_width(kind: str, cfg: EngineConfig) -> int:
    """Bits of record ``kind``'s payload."""
    fields = leaves(kind, cfg)
    return fields[-1].offset + fields[-1].width if fields else 0
