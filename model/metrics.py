"""Error metrics between two renderings, in 8-bit LSBs, and an error image.

Both images become float in [0, 1] first (integer codes divided by their
maximum). Whole-frame figures: ``max_abs_lsb`` and ``mean_abs_lsb`` are
``|a − b| · 255`` over all channels of every pixel; ``psnr_db`` is
``10·log10(1 / MSE)`` on the [0, 1] values (infinite for equal images);
``differing_pixels`` counts pixels where any channel differs once both are
rounded to 8 bits; ``pixels`` counts the frame's pixels.

Objects cover a part of the frame only, and the background is equal in
every rendering, so whole-frame means and PSNR flatter the engine. Given a
coverage mask (:func:`coverage_mask`), ``covered`` holds the same
``psnr_db``, ``mean_abs_lsb``, ``max_abs_lsb`` and ``pixels`` over the
pixels some fragment reached. Every comparison in the project reports both.
"""

from __future__ import annotations

import math

import numpy as np

from gbump.model.errors import GbumpError
from gbump.model.image_io import to_float

__all__ = ["compare_images", "coverage_mask", "error_image", "json_ready"]


def _pair(a, b, a_max, b_max):
    fa, fb = to_float(a, a_max), to_float(b, b_max)
    if fa.shape != fb.shape:
        raise GbumpError(f"cannot compare images of shapes {fa.shape} and {fb.shape}")
    return fa, fb


def coverage_mask(shape, xy) -> np.ndarray:
    """(height, width) booleans: the pixels at ``xy = (x, y)`` (fragment positions), of an image of ``shape``."""
    mask = np.zeros(shape[:2], dtype=bool)
    x, y = xy
    if len(x):
        mask[np.asarray(y, dtype=np.intp), np.asarray(x, dtype=np.intp)] = True
    return mask


def _figures(diff):
    mse = float(np.mean(diff ** 2)) if diff.size else 0.0
    return {
        "psnr_db": math.inf if mse == 0 else 10 * math.log10(1.0 / mse),
        "max_abs_lsb": float(diff.max() * 255) if diff.size else 0.0,
        "mean_abs_lsb": float(diff.mean() * 255) if diff.size else 0.0,
    }


# What _figures gives for differences that are all zero, however many (none included).
_ZERO_FIGURES = {"psnr_db": math.inf, "max_abs_lsb": 0.0, "mean_abs_lsb": 0.0}


def _same_codes(a, b, a_max, b_max) -> bool:
    """``a`` and ``b`` are the same integer codes at the same maximum."""
    a, b = np.asarray(a), np.asarray(b)
    return (np.issubdtype(a.dtype, np.integer) and a.dtype == b.dtype and a_max is not None and a_max == b_max
            and np.array_equal(a, b))


def compare_images(a, b, a_max: int | None = None, b_max: int | None = None, covered=None) -> dict:
    """Whole-frame figures of ``|a − b|`` and, with a ``covered`` mask, the covered pixels' under ``covered``."""
    if _same_codes(a, b, a_max, b_max):
        # Every difference is zero (co-simulation's usual case): no float copies of the frames.
        shape, differing = np.shape(a), 0

        def figures(mask=None):
            return dict(_ZERO_FIGURES)
    else:
        fa, fb = _pair(a, b, a_max, b_max)
        shape, diff = fa.shape, np.abs(fa - fb)
        a8 = np.floor(np.clip(fa, 0, 1) * 255 + 0.5)
        b8 = np.floor(np.clip(fb, 0, 1) * 255 + 0.5)
        differing = int(np.count_nonzero(np.any(a8 != b8, axis=-1)))

        def figures(mask=None):
            return _figures(diff if mask is None else diff[mask])
    report = {**figures(), "differing_pixels": differing, "pixels": int(shape[0] * shape[1])}
    if covered is not None:
        covered = np.asarray(covered, dtype=bool)
        if covered.shape != shape[:2]:
            raise GbumpError(f"coverage mask of shape {covered.shape} does not fit images of shape {shape}")
        report["covered"] = {**figures(covered), "pixels": int(np.count_nonzero(covered))}
    return report


def json_ready(metrics: dict) -> dict:
    """The same figures with an infinite PSNR (equal images) as None: JSON has no infinity."""
    out = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            out[key] = json_ready(value)
        elif isinstance(value, float) and math.isinf(value):
            out[key] = None
        else:
            out[key] = value
    return out


def error_image(a, b, a_max: int | None = None, b_max: int | None = None, gain: float = 8.0) -> np.ndarray:
    """Float image of ``|a − b| · gain`` (per channel, clipped to 1): differences made visible."""
    fa, fb = _pair(a, b, a_max, b_max)
    return np.clip(np.abs(fa - fb) * gain, 0.0, 1.0)
