"""Stream records to packed payload words and back, from the bit layouts of ``ports.json``.

A payload port's layout is a list of scalar fields (name, offset from the
LSB, width, signedness), as :func:`gbump.hdl.layouts.leaf_fields` gives
them. A field name ``base_slot[comp]`` (``light_0[2]``, ``k_3``,
``gouraud[1]``, ``enable``) names column ``base`` of a record array, light
slot ``slot`` and component ``comp``; each further index goes one axis
deeper (``half_vertex_0[1][2]``: slot 0, vertex 1, component 2). Packing
works on whole columns: one pass per field, never per record, into
little-endian uint32 words (word 0 holds bits 0..31), the layout of a
Verilator wide signal.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from gbump.model.errors import GbumpError

__all__ = ["Field", "words_for", "pack", "unpack", "record_columns"]

_NAME = re.compile(r"^(?P<base>[A-Za-z_]*?)(?:_(?P<slot>\d+))?(?P<comps>(?:\[\d+\])*)$")


@dataclass(frozen=True)
class Field:
    """One scalar field of a payload."""

    name: str
    offset: int
    width: int
    signed: bool

    @classmethod
    def from_json(cls, doc: dict) -> "Field":
        return cls(str(doc["name"]), int(doc["offset"]), int(doc["width"]), bool(doc["signed"]))

    @property
    def lowest(self) -> int:
        return -(1 << (self.width - 1)) if self.signed else 0

    @property
    def highest(self) -> int:
        return (1 << (self.width - 1)) - 1 if self.signed else (1 << self.width) - 1


def words_for(width: int) -> int:
    """uint32 words that hold ``width`` bits (at least one)."""
    return max(1, -(-width // 32))


def record_columns(records: np.ndarray, fields, extra=None) -> dict:
    """The int64 column of ``records`` that each field names; ``extra`` maps names
    that are not record fields (``first``) to their columns."""
    extra = extra or {}
    columns = {}
    for f in fields:
        if f.name in extra:
            columns[f.name] = np.asarray(extra[f.name], dtype=np.int64)
            continue
        match = _NAME.match(f.name)
        if match is None or match["base"] not in (records.dtype.names or ()):
            raise GbumpError(f"payload field '{f.name}' names no field of the records ({', '.join(records.dtype.names)})")
        base, slot = match["base"], match["slot"]
        column = records[base]
        if slot is not None:
            column = column[:, int(slot)]
        for comp in re.findall(r"\d+", match["comps"]):
            column = column[:, int(comp)]
        columns[f.name] = column.astype(np.int64)
    return columns


def pack(fields, columns: dict, count: int, width: int, what: str) -> np.ndarray:
    """(count, words) uint32 words of a ``width``-bit payload; a value that does not fit
    its field raises :class:`GbumpError` naming ``what``, the record and the field."""
    words = np.zeros((count, words_for(width)), dtype=np.uint64)
    for f in fields:
        value = columns[f.name]
        bad = (value < f.lowest) | (value > f.highest)
        if np.any(bad):
            i = int(np.argmax(bad))
            kind = "signed" if f.signed else "unsigned"
            raise GbumpError(f"{what} {i}: field {f.name} = {int(value[i])} does not fit {f.width} {kind} bits")
        bits = (value & ((1 << f.width) - 1)).astype(np.uint64)
        word, shift = divmod(f.offset, 32)
        words[:, word] |= (bits << np.uint64(shift)) & np.uint64(0xFFFF_FFFF)
        if shift + f.width > 32:
            words[:, word + 1] |= bits >> np.uint64(32 - shift)
    return words.astype(np.uint32)


def unpack(fields, words: np.ndarray) -> dict:
    """Each field's int64 column from (count, words) uint32 payload words."""
    words = np.asarray(words, dtype=np.uint64)
    out = {}
    for f in fields:
        word, shift = divmod(f.offset, 32)
        bits = words[:, word] >> np.uint64(shift)
        if shift + f.width > 32:
            bits |= words[:, word + 1] << np.uint64(32 - shift)
        value = (bits & np.uint64((1 << f.width) - 1)).astype(np.int64)
        if f.signed:
            value = np.where(value >> (f.width - 1), value - (1 << f.width), value)
        out[f.name] = value
    return out
