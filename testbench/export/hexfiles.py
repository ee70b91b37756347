"""Payload words as ``$readmemh`` text: one record per line, most significant digit first.

A line holds exactly ``ceil(width / 4)`` hex digits of one record, so that a
``reg [width-1:0] mem [0:n-1]`` reads it whole in any Verilog simulator. The
words are the little-endian uint32 rows every engine drives
(:mod:`gbump.testbench.simulation.packing`); the conversion is whole-array
NumPy, never a loop over records.
"""

from __future__ import annotations

import numpy as np

__all__ = ["hex_lines"]

_DIGITS = np.frombuffer(b"0123456789abcdef", dtype=np.uint8)


def hex_lines(words: np.ndarray, width: int) -> bytes:
    """(count, words) uint32 rows of a ``width``-bit payload as ``$readmemh`` text."""
    words = np.ascontiguousarray(words, dtype=np.uint32)
    count, per_row = words.shape
    digits = -(-width // 4)
    if digits > 8 * per_row:
        raise ValueError(f"{per_row} words hold {8 * per_row} hex digits, not the {digits} of {width} bits")
    # Big-endian bytes of the reversed words: the most significant nibble first.
    octets = words[:, ::-1].astype(">u4").view(np.uint8).reshape(count, 4 * per_row)
    nibbles = np.stack([octets >> 4, octets & 15], axis=2).reshape(count, 8 * per_row)[:, 8 * per_row - digits:]
    text = np.empty((count, digits + 1), dtype=np.uint8)
    text[:, :digits] = _DIGITS[nibbles]
    text[:, digits] = ord("\n")
    return text.tobytes()
