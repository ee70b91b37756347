"""Every size limit of the tool, in one place, each with the memory it stands for.

An input that would need more than :data:`MEMORY_LIMIT` is refused before
any work starts, with one line naming the limit and the memory the input
would take; ``docs/scenes.md`` states the limits. The estimates are peak
resident memory per unit of work, measured with ``/usr/bin/time -f %M`` on
``gbump render`` (the numbers beside each constant) and rounded up; when an
optimisation changes what a stage holds, its estimate here changes with it.
"""

from __future__ import annotations

from gbump.model.errors import GbumpError

__all__ = ["MEMORY_LIMIT", "MAX_FRAME_SIDE", "MAX_MAP_SIDE", "frame_memory", "mesh_memory", "map_memory",
           "image_memory", "stream_memory", "check_frame", "check_stream", "check_mesh", "check_map", "check_image", "gib"]

MEMORY_LIMIT = 6 << 30          # bytes one command may plan to hold (a third of a 24 GiB machine's share)
MAX_FRAME_SIDE = 16384          # pixels, either side of a frame
MAX_MAP_SIDE = 4096             # texels, either side of a procedural bump map (its ``size``)

_BASE = 200 << 20               # the interpreter, NumPy, OpenImageIO and the scene's own tables
# The visible render (model/pipeline/visible.py): depth, last-writer and image buffers (4 + 4 + 6
# bytes a pixel) and each batch's spans (32 bytes a span, 0.3 bytes a pixel on bench-torus at
# 16384²; nothing kept per fragment); then the image written (its 6 bytes a pixel, the 8-bit
# copy, the copy read back and the encoder's), the peak at large sizes: 18 bytes a pixel; and one
# shading part's working set on each of two threads, at most 384 MiB, no more than a frame's
# worth of candidate pixels in a small frame (192 bytes each). Measured on bench-torus: 4096²
# 0.67 GB, 8192² 1.56 GB, 16384² 5.36 GB.
_FRAME_BYTES_PER_PIXEL = 18
_FRAME_BATCH = 384 << 20
_BATCH_BYTES_PER_PIXEL = 192
# Co-simulation and the vector export keep the frame's whole stream (every fragment the early
# depth test passes, its records, packed words and the engine's copy): 520 bytes a fragment on
# bench-torus (1024²: 0.33 GB for 474,308 fragments; 2048²: 1.07 GB for 1,897,132). The
# estimate allows one fragment a pixel.
_STREAM_BYTES_PER_FRAGMENT = 520
# A sphere of 256x256 and 512x512 segments: 644 bytes per triangle (geometry, bump frames, set-up).
_MESH_BYTES_PER_TRIANGLE = 700
# sphere-caps at 1024² and 2048²: 114 bytes per texel (heights, normals, palette encoding).
_MAP_BYTES_PER_TEXEL = 120
# An image read as float64 channels, flipped and converted once: three copies of its pixels.
_IMAGE_BYTES_PER_SAMPLE = 24


def gib(n_bytes: float) -> str:
    return f"{n_bytes / (1 << 30):.1f} GiB"


def frame_memory(width: int, height: int) -> int:
    """Peak bytes of rendering one frame of ``width`` x ``height``."""
    pixels = width * height
    return _BASE + min(_FRAME_BATCH, _BATCH_BYTES_PER_PIXEL * pixels) + _FRAME_BYTES_PER_PIXEL * pixels


def stream_memory(width: int, height: int) -> int:
    """Peak bytes of co-simulating (or exporting) one frame: its whole fragment stream."""
    return _BASE + _STREAM_BYTES_PER_FRAGMENT * width * height


def mesh_memory(triangles: int) -> int:
    """Peak bytes of a mesh of ``triangles`` through geometry and set-up."""
    return _BASE + _MESH_BYTES_PER_TRIANGLE * triangles


def map_memory(cols: int, rows: int) -> int:
    """Peak bytes of building a bump map (and its palette) of ``cols`` x ``rows`` texels."""
    return _BASE + _MAP_BYTES_PER_TEXEL * cols * rows


def image_memory(width: int, height: int, channels: int) -> int:
    """Peak bytes of reading an image file of that size."""
    return _BASE + _IMAGE_BYTES_PER_SAMPLE * width * height * channels


def _refuse(what: str, need: int) -> None:
    if need > MEMORY_LIMIT:
        raise GbumpError(f"{what} would take about {gib(need)}, over the memory limit of {gib(MEMORY_LIMIT)} "
                         "(docs/scenes.md, size limits)")


def check_frame(width: int, height: int) -> None:
    """Refuse a frame too large to render."""
    if not (1 <= width <= MAX_FRAME_SIDE and 1 <= height <= MAX_FRAME_SIDE):
        raise GbumpError(f"frame size {width}x{height}: each side must be between 1 and {MAX_FRAME_SIDE}")
    _refuse(f"a frame of {width}x{height}", frame_memory(width, height))


def check_stream(width: int, height: int) -> None:
    """Refuse a frame whose whole stream is too large to co-simulate or export."""
    check_frame(width, height)
    _refuse(f"the fragment stream of a {width}x{height} frame", stream_memory(width, height))


def check_mesh(triangles: int, where: str) -> None:
    """Refuse a mesh of too many triangles; ``where`` names the key that asks for them."""
    _refuse(f"{where}: {triangles:,} triangles", mesh_memory(triangles))


def check_map(cols: int, rows: int, where: str) -> None:
    """Refuse a bump map of too many texels."""
    _refuse(f"{where}: a map of {cols}x{rows} texels", map_memory(cols, rows))


def check_image(width: int, height: int, channels: int, where: str) -> None:
    """Refuse an image file too large to read (before its pixels are read)."""
    _refuse(f"{where}: an image of {width}x{height}x{channels}", image_memory(width, height, channels))
