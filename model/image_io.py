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

from gbump.model.errors import GbumpError, SceneError
from gbump.model.files import atomic_path, input_file, output_file, quiet_stderr, short_write
from gbump.model.limits import check_image

__all__ = ["read_image", "write_image", "check_image_output", "to_float", "WRITTEN_ALWAYS", "load_meanwhile"]

_FLOAT_FORMATS = {".exr", ".hdr", ".pfm"}


def _oiio():
    """OpenImageIO, imported when an image is first read or written: loading it takes a
    tenth of a second or more, which a run that writes no image need not spend."""
    import OpenImageIO

    return OpenImageIO


def load_meanwhile() -> None:
    """Load OpenImageIO on a thread of its own, for an image written after other work: the
    load overlaps that work where it waits on NumPy and the kernels, which release the GIL."""
    import threading

    def load():
        try:
            _oiio()
        except Exception:   # the write that needs the library meets the failure itself
            pass

    threading.Thread(target=load, name="gbump-oiio", daemon=True).start()


def read_image(path, where: str | None = None, size: tuple | None = None, check_size=None) -> np.ndarray:
    """The image at ``path`` as float64 (rows, cols, channels) in the file's own range.

    With ``size`` (cols, rows) the image is resampled to that size with a
    triangle filter, whose weights are never negative: no value leaves the
    range of its neighbours. ``check_size(cols, rows)``, if given, sees the
    size of the result before any pixel is read, to refuse it.
    """
    oiio = _oiio()
    label = where or str(path)
    input_file(path, "image", SceneError, where)
    with quiet_stderr():
        inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise SceneError(f"{label}: cannot read image '{path}': {_one_line(oiio.geterror()) or 'unknown format'}")
    try:
        spec = inp.spec()
        check_image(spec.width, spec.height, spec.nchannels, label)
        if size is not None:
            check_image(*size, spec.nchannels, label)
        if check_size is not None:
            check_size(*(size or (spec.width, spec.height)))
        with quiet_stderr():
            pixels = inp.read_image(format="float")
    finally:
        inp.close()
    if pixels is None:
        raise SceneError(f"{label}: cannot read the pixels of image '{path}': {_one_line(oiio.geterror())}")
    if size is not None and tuple(size) != (spec.width, spec.height):
        pixels = _resample(np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, -1), size)
    pixels = np.asarray(pixels, dtype=np.float64)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if not np.all(np.isfinite(pixels)):
        raise SceneError(f"{label}: image '{path}' holds NaN or infinite values")
    return pixels


def _resample(pixels: np.ndarray, size) -> np.ndarray:
    oiio = _oiio()
    cols, rows = size
    source = oiio.ImageBuf(oiio.ImageSpec(pixels.shape[1], pixels.shape[0], pixels.shape[2], oiio.FLOAT))
    source.set_pixels(oiio.ROI(), pixels)
    resized = oiio.ImageBufAlgo.resize(source, filtername="triangle",
                                       roi=oiio.ROI(0, cols, 0, rows, 0, 1, 0, pixels.shape[2]))
    return resized.get_pixels(oiio.FLOAT)


def to_float(image, color_max: int | None = None) -> np.ndarray:
    """Float64 in [0, 1] from float pixels or from integer codes with maximum ``color_max``."""
    image = np.asarray(image)
    if np.issubdtype(image.dtype, np.integer):
        if color_max is None:
            raise GbumpError("integer image codes need their maximum (color_max) to become floats")
        return image.astype(np.float64) / color_max
    return image.astype(np.float64)


_CONVERT_PIXELS = 1 << 20


def write_image(path, image, color_max: int | None = None) -> None:
    """Write float pixels in [0, 1] or integer codes (with ``color_max``) to ``path``, atomically.

    The file is read back before it replaces ``path``: its pixels must be the
    ones written, so a truncated or damaged file never takes the old one's place.
    """
    oiio = _oiio()
    path = check_image_output(path)
    image = np.asarray(image)
    rows, cols, channels = image.shape
    if path.suffix.lower() in _FLOAT_FORMATS:
        fmt, dtype, convert = oiio.FLOAT, np.float32, lambda pixels: pixels.astype(np.float32)
    elif color_max is not None and color_max > 255 or (color_max is None and path.suffix.lower() in {".tif", ".tiff"}):
        fmt, dtype = oiio.UINT16, np.uint16
        convert = lambda pixels: np.floor(np.clip(pixels, 0, 1) * 65535 + 0.5).astype(np.uint16)  # noqa: E731
    else:
        fmt, dtype = oiio.UINT8, np.uint8
        convert = lambda pixels: np.floor(np.clip(pixels, 0, 1) * 255 + 0.5).astype(np.uint8)  # noqa: E731
    data = np.empty((rows, cols, channels), dtype)
    convert = _by_code(convert, image, color_max)
    # A few rows at a time: a whole 16384² frame in float64 would be 6 GiB, and each step a copy.
    step = max(_CONVERT_PIXELS // max(cols, 1), 1)
    for top in range(0, rows, step):
        data[top:top + step] = convert(image[top:top + step])
    with atomic_path(path, lambda tmp: _check_written(tmp, path, data, fmt)) as tmp, quiet_stderr():
        out = oiio.ImageOutput.create(str(tmp))
        spec = oiio.ImageSpec(cols, rows, channels, fmt)
        # PNG: zlib's fastest level without row filters writes a 1024² frame in a seventh of the
        # default's time (0.07 s against 0.5 s) for a file about 4 % larger; other formats ignore these.
        spec.attribute("png:compressionLevel", 1)
        spec.attribute("png:filter", 8)   # PNG_FILTER_NONE
        if not out.open(str(tmp), spec):
            raise GbumpError(f"{path}: cannot open for writing: {_one_line(out.geterror())}")
        try:
            written = out.write_image(data)
        finally:
            closed = out.close()
        if not (written and closed):
            out.geterror()  # the library's words name the temporary file; ours name the cause
            raise GbumpError(f"{path}: cannot write the image: {short_write(tmp)}")


def _by_code(convert, image: np.ndarray, color_max: int | None):
    """``convert`` of ``to_float`` as a function of the image's pixels.

    Integer codes take it from a table of every code's conversion: the same
    arithmetic on the same values, so the same result, without a float64 copy
    of the image. A code outside [0, color_max] converts as the nearest end,
    as the conversion clips to [0, 1]. When the table is the identity (8-bit
    codes into 8 bits), the clipped codes themselves are the result.
    """
    if color_max is None or not np.issubdtype(image.dtype, np.integer):
        return lambda pixels: convert(to_float(pixels, color_max))
    codes = np.arange(color_max + 1)
    table = convert(to_float(codes, color_max))
    if np.array_equal(table, codes) and np.can_cast(np.min_scalar_type(color_max), image.dtype):
        low, high = image.dtype.type(0), image.dtype.type(color_max)   # clipping in the codes' own type is fast
        return lambda pixels: np.clip(pixels, low, high).astype(table.dtype)
    return lambda pixels: np.take(table, pixels, mode="clip")


# Suffixes of formats that every OpenImageIO build writes (tests/test_files.py asks the
# installed one): a path with one of them is checked without loading the library, which a
# render would otherwise load at its start instead of when it writes.
WRITTEN_ALWAYS = frozenset({".png", ".exr", ".tif", ".tiff", ".hdr", ".jpg", ".jpeg", ".bmp", ".tga"})


def check_image_output(path) -> Path:
    """``path`` as an image to write: a file (its folder created if missing) in a format OpenImageIO writes.

    The verbs call this before their long work, so a bad output path fails first.
    """
    path = output_file(path)
    if path.suffix.lower() in WRITTEN_ALWAYS:
        return path
    oiio = _oiio()
    if oiio.ImageOutput.create(str(path)) is None:
        oiio.geterror()
        raise GbumpError(f"{path}: cannot write this image format ({path.suffix or 'no suffix'}): "
                         "use .png, .exr, .tif or another format OpenImageIO writes")
    return path


def _check_written(tmp: Path, path: Path, data: np.ndarray, fmt) -> None:
    oiio = _oiio()
    back = None
    with quiet_stderr():
        inp = oiio.ImageInput.open(str(tmp))
        if inp is not None:
            try:
                back = inp.read_image(format=fmt)
            finally:
                inp.close()
    oiio.geterror()  # the reader's complaint, if any, is replaced by the one line below
    back = None if back is None else np.asarray(back)
    if back is None or back.size != data.size or not _same_bytes(back.reshape(data.shape), data):
        raise GbumpError(f"{path}: cannot write the image: the file read back is not the image written, "
                         f"{short_write(tmp)}")


def _same_bytes(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bit for bit (a NaN equals itself, -0.0 differs from 0.0), without copying either."""
    return a.dtype == b.dtype and np.array_equal(np.ascontiguousarray(a).view(np.uint8),
                                                 np.ascontiguousarray(b).view(np.uint8))


def _one_line(text: str) -> str:
    return " ".join(text.split())
