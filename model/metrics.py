"""Error metrics between two renderings, in 8-bit LSBs, and an error image.

Both images become float in [0, 1] first (integer codes divided by their
maximum). ``max_abs_lsb`` and ``mean_abs_lsb`` are ``|a − b| · 255`` over all
channels; ``psnr_db`` is ``10·log10(1 / MSE)`` on the [0, 1] values
(infinite for equal images); ``differing_pixels`` counts pixels where any
channel differs once both are rounded to 8 bits.
"""

from __future__ import annotations

import math

import numpy as np

from gbump.model.errors import GbumpError
from gbump.model.image_io import to_float

__all__ = ["compare_images", "error_image"]


def _pair(a, b, a_max, b_max):
    fa, fb = to_float(a, a_max), to_float(b, b_max)
    if fa.shape != fb.shape:
        raise GbumpError(f"cannot compare images of shapes {fa.shape} and {fb.shape}")
    return fa, fb


def compare_images(a, b, a_max: int | None = None, b_max: int | None = None) -> dict:
    fa, fb = _pair(a, b, a_max, b_max)
    diff = np.abs(fa - fb)
    mse = float(np.mean(diff ** 2)) if diff.size else 0.0
    a8 = np.floor(np.clip(fa, 0, 1) * 255 + 0.5)
    b8 = np.floor(np.clip(fb, 0, 1) * 255 + 0.5)
    return {
        "psnr_db": math.inf if mse == 0 else 10 * math.log10(1.0 / mse),
        "max_abs_lsb": float(diff.max() * 255) if diff.size else 0.0,
        "mean_abs_lsb": float(diff.mean() * 255) if diff.size else 0.0,
        "differing_pixels": int(np.count_nonzero(np.any(a8 != b8, axis=-1))),
        "pixels": int(fa.shape[0] * fa.shape[1]),
    }


def error_image(a, b, a_max: int | None = None, b_max: int | None = None, gain: float = 8.0) -> np.ndarray:
    """Float image of ``|a − b| · gain`` (per channel, clipped to 1): differences made visible."""
    fa, fb = _pair(a, b, a_max, b_max)
    return np.clip(np.abs(fa - fb) * gain, 0.0, 1.0)
