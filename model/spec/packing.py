"""Records to payload words and back: the one packer of every engine, test and vector file.

A payload is the bits of one record (``model/spec/record_fields.py``, LSB
first) as little-endian uint32 words: word 0 holds bits 0..31, the layout
of a Verilator wide signal and of ``$readmemh`` lines read word by word.
Both directions work on whole columns (one NumPy pass per scalar field,
never per record)::

    words = pack("bump_state", cfg, stream.triangles)     # (T, words) uint32
    columns = unpack("bump_state", cfg, words)            # {"enable": (T,) int64, ...}
"""

from __future__ import annotations

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.spec.record_fields import field_axes, leaves, record_width

__all__ = ["words_for", "pack", "unpack", "put_bits", "get_bits", "as_ints", "from_ints"]


def words_for(width: int) -> int:
    """uint32 words that hold ``width`` bits (at least one)."""
    return max(1, -(-width // 32))


def pack(kind: str, cfg: EngineConfig, records, **columns) -> np.ndarray:
    """(N, words) uint32 payload words of record ``kind`` for ``cfg``.

    ``records`` is a structured array or a mapping of field name to array (N, [slot,] components);
    ``columns`` adds or replaces fields by name (``first=`` for fragments). A value that
    does not fit its field raises :class:`GbumpError` naming the record, its index and the field.
    """
    what = kind.replace("_", " ")
    fields = leaves(kind, cfg)
    columns_of_words = None
    for leaf in fields:
        source = columns[leaf.field] if leaf.field in columns else _column(records, leaf.field, what)
        value = np.asarray(source)[(slice(None),) + leaf.index].astype(np.int64)
        if columns_of_words is None:
            # Word-major, so that each word a field lands in is one contiguous column.
            columns_of_words = np.zeros((words_for(record_width(kind, cfg)), len(value)), dtype=np.uint64)
        lowest, highest = (-(1 << (leaf.width - 1)), (1 << (leaf.width - 1)) - 1) if leaf.signed else (0, (1 << leaf.width) - 1)
        if len(value) and (value.min() < lowest or value.max() > highest):
            i = int(np.argmax((value < lowest) | (value > highest)))
            kind_of = "signed" if leaf.signed else "unsigned"
            raise GbumpError(f"{what} {i}: field {leaf.name} = {int(value[i])} does not fit {leaf.width} {kind_of} bits")
        put_bits(columns_of_words.T, value, leaf.offset, leaf.width)
    if columns_of_words is None:
        raise GbumpError(f"{what}: the configuration gives this record no fields")
    words = np.empty(columns_of_words.shape[::-1], dtype=np.uint32)
    for word, column in enumerate(columns_of_words):
        words[:, word] = column
    return words


def _column(records, name, what):
    try:
        return records[name]
    except (KeyError, ValueError):
        raise GbumpError(f"{what}: the records have no field '{name}'") from None


def unpack(kind: str, cfg: EngineConfig, words) -> dict:
    """Each field of record ``kind`` as an int64 array (N, [slot,] components) from
    (N, words) uint32 payload words; signed fields sign-extended."""
    words = _rows(np.asarray(words, dtype=np.uint64))
    out = {name: np.zeros((len(words),) + axes, dtype=np.int64) for name, axes in field_axes(kind, cfg).items()}
    for leaf in leaves(kind, cfg):
        out[leaf.field][(slice(None),) + leaf.index] = get_bits(words, leaf.offset, leaf.width, leaf.signed)
    return out


def put_bits(words, value, offset: int, width: int) -> None:
    """OR the low ``width`` bits of each ``value`` (int64, two's complement) into bits
    ``offset``.. of each row of ``words`` ((N, words) uint64 holding 32-bit words)."""
    bits = (np.asarray(value, dtype=np.int64) & ((1 << width) - 1)).view(np.uint64)
    for word in range(offset // 32, (offset + width - 1) // 32 + 1):
        shift = word * 32 - offset   # where this word's bit 0 sits in the value
        part = bits >> np.uint64(shift) if shift >= 0 else bits << np.uint64(-shift)
        if width - shift > 32:   # the value's bits reach past this word
            part &= np.uint64(0xFFFF_FFFF)
        words[:, word] |= part


def get_bits(words, offset: int, width: int, signed: bool = False) -> np.ndarray:
    """Bits ``offset``.. (``width`` of them, at most 63) of each row of ``words`` as int64,
    sign-extended if ``signed``."""
    words = np.asarray(words, dtype=np.uint64)
    bits = None
    for word in range(offset // 32, (offset + width - 1) // 32 + 1):
        shift = word * 32 - offset
        part = words[:, word] << np.uint64(shift) if shift >= 0 else words[:, word] >> np.uint64(-shift)
        if bits is None:
            bits = part   # a new array: the shift copies
        else:
            bits |= part
    bits &= np.uint64((1 << width) - 1)
    value = bits.view(np.int64)   # at most 63 bits: the same value, without a copy
    if signed:
        value = np.where(value >> (width - 1), value - (1 << width), value)
    return value


def _rows(words):
    """One row per record, also for one-word payloads given as a flat array."""
    return words[:, None] if words.ndim == 1 else words


def as_ints(words) -> list[int]:
    """Payload words (N, words) as N Python integers (what a simulator's port takes)."""
    words = _rows(np.ascontiguousarray(words, dtype="<u4"))
    return [int.from_bytes(row.tobytes(), "little") for row in words]


def from_ints(values, width: int) -> np.ndarray:
    """The (N, words) uint32 words of N payload integers of ``width`` bits."""
    count = words_for(width)
    blob = b"".join(int(v).to_bytes(4 * count, "little") for v in values)
    return np.frombuffer(blob, dtype="<u4").reshape(len(values), count).astype(np.uint32)
