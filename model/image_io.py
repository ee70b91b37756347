"""Every image read and write of the project, through OpenImageIO.

Images in memory are NumPy arrays (rows, cols, channels), row 0 at the top:
float64 in [0, 1], or unsigned integer codes with a stated maximum. Files
take whatever OpenImageIO writes; integer formats (PNG, TIFF, …) get 8 bits
per channel, or 16 when the codes need more, float formats (EXR, HDR) get
the values as they are.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from gbump.model.errors import GbumpError, SceneError

__all__ = ["read_image", "write_image", "to_float"]

_FLOAT_FORMATS = {".exr", ".hdr", ".pfm"}


def read_image(path, where: str | None = None) -> np.ndarray:
    """The image at ``path`` as float64 (rows, cols, channels) in the file's own range."""
    label = where or str(path)
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise SceneError(f"{label}: cannot read image '{path}': {oiio.geterror() or 'unknown format'}")
    try:
        pixels = inp.read_image(format="float")
    finally:
        inp.close()
    if pixels is None:
        raise SceneError(f"{label}: cannot read the pixels of image '{path}': {oiio.geterror()}")
    pixels = np.asarray(pixels, dtype=np.float64)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if not np.all(np.isfinite(pixels)):
        raise SceneError(f"{label}: image '{path}' holds NaN or infinite values")
    return pixels


def to_float(image, color_max: int | None = None) -> np.ndarray:
    """Float64 in [0, 1] from float pixels or from integer codes with maximum ``color_max``."""
    image = np.asarray(image)
    if np.issubdtype(image.dtype, np.integer):
        if color_max is None:
            raise GbumpError("integer image codes need their maximum (color_max) to become floats")
        return image.astype(np.float64) / color_max
    return image.astype(np.float64)


def write_image(path, image, color_max: int | None = None) -> None:
    """Write float pixels in [0, 1] or integer codes (with ``color_max``) to ``path``."""
    path = Path(path)
    pixels = to_float(image, color_max)
    rows, cols, channels = pixels.shape
    out = oiio.ImageOutput.create(str(path))
    if out is None:
        raise GbumpError(f"{path}: cannot write this image format: {oiio.geterror()}")
    if path.suffix.lower() in _FLOAT_FORMATS:
        data, fmt = pixels.astype(np.float32), oiio.FLOAT
    elif color_max is not None and color_max > 255 or (color_max is None and path.suffix.lower() in {".tif", ".tiff"}):
        data, fmt = np.floor(np.clip(pixels, 0, 1) * 65535 + 0.5).astype(np.uint16), oiio.UINT16
    else:
        data, fmt = np.floor(np.clip(pixels, 0, 1) * 255 + 0.5).astype(np.uint8), oiio.UINT8
    if not out.open(str(path), oiio.ImageSpec(cols, rows, channels, fmt)):
        raise GbumpError(f"{path}: cannot open for writing: {out.geterror()}")
    try:
        if not out.write_image(data):
            raise GbumpError(f"{path}: cannot write the image: {out.geterror()}")
    finally:
        out.close()
