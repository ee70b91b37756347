"""Integer helpers that define the engine's rounding, written once.

Every rounding in the engine is *round half up* on a non-negative value,
``(x + 2**(s-1)) >> s``, which costs one adder in hardware. Every function here
works on whole NumPy integer arrays (int64), never per element.
"""

from __future__ import annotations

import numpy as np

__all__ = ["round_shift", "signed_code", "signed_scale", "unorm_code", "mul_unorm", "decode_signed"]


def round_shift(x, shift: int):
    """Round-half-up right shift of a non-negative integer array by ``shift`` bits."""
    x = np.asarray(x, dtype=np.int64)
    if shift <= 0:
        return x << -shift
    return (x + (1 << (shift - 1))) >> shift


def signed_scale(bits: int) -> int:
    """The code of 1.0 in a signed vector component: ``2**(bits-1) - 1``."""
    return (1 << (bits - 1)) - 1


def signed_code(values, bits: int):
    """Quantize floats in [-1, 1] to signed codes with 1.0 = 2**(bits-1) - 1.

    Round half up; ±1.0 are exact codes, so a unit vector along an axis (the
    unperturbed normal, a light straight overhead) loses nothing, and
    negation stays exact. Values beyond ±1 saturate.
    """
    one = signed_scale(bits)
    codes = np.floor(np.asarray(values, dtype=np.float64) * one + 0.5)
    return np.clip(codes, -one, one).astype(np.int64)


def decode_signed(codes, bits: int):
    return np.asarray(codes, dtype=np.float64) / signed_scale(bits)


def unorm_code(values, scale: int):
    """Quantize floats in [0, 1] to unsigned codes 0..scale (round half up, saturate)."""
    codes = np.floor(np.asarray(values, dtype=np.float64) * scale + 0.5)
    return np.clip(codes, 0, scale).astype(np.int64)


def mul_unorm(a, b, bits: int):
    """``round(a * b / (2**bits - 1))`` for unsigned ``bits``-wide colour codes.

    The hardware form: ``t = a*b + 2**(bits-1); (t + (t >> bits)) >> bits``,
    two adders and no divider. It equals exact rounding for every pair of
    codes (checked exhaustively for 4 to 12 bits in the tests), and ties cannot
    occur because ``2**bits - 1`` is odd.
    """
    t = np.asarray(a, dtype=np.int64) * np.asarray(b, dtype=np.int64) + (1 << (bits - 1))
    return (t + (t >> bits)) >> bits
