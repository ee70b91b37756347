"""The model's fixed render of a scene for co-simulation, kept on disk by what determines it.

A co-simulation needs the model's stream, its colours and its image; they
depend only on the scene (its description and the files it names), the
configuration, the frame size, whether skipping is on and the model's code.
:func:`model_render` keys the render by the digest of all of these
(``gbump.model.cache``), so a second co-simulation of the same frame spends
its time in the simulator, not in the model.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

import gbump.model
from gbump.model import cache
from gbump.model.config import EngineConfig
from gbump.model.spec.records import FragmentStream

__all__ = ["model_render", "scene_key"]

_STREAMS = cache.DiskCache("streams", 2 << 30)
_STATS = ("stage", "skip", "fragments", "drawn", "triangles")
# An entry's arrays: the stream's, then the rest of the render's.
_STREAM_ARRAYS = ("triangles", "fragments", "power_tables", "palette")
_RENDER_ARRAYS = ("image", "colors", "background", "stats")


def _model_code() -> bytes:
    root = Path(gbump.model.__file__).parent
    return b"".join(path.read_bytes() for path in sorted(root.rglob("*.py")))


def _parts(value):
    """Everything a scene value holds, arrays as bytes, in a stable order."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__name__, *(_parts(getattr(value, f.name)) for f in dataclasses.fields(value)))
    if isinstance(value, np.ndarray):
        return (value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, (list, tuple)):
        return tuple(_parts(v) for v in value)
    if isinstance(value, dict):
        return tuple((k, _parts(v)) for k, v in sorted(value.items()))
    return repr(value)


def scene_key(scene) -> tuple:
    """The scene's content: its description and the bytes of every file it names."""
    files = []
    for obj in scene.objects:
        for name in (obj.mesh.file, obj.bump.file, obj.material.texture):
            if name and name != "checker":
                try:
                    files.append((Path(scene.base_dir) / name).read_bytes())
                except OSError:
                    files.append(repr(name).encode())   # the render will name what is wrong
    return (_parts(dataclasses.replace(scene, source="", base_dir=Path("."))), *files)


def model_render(scene, cfg: EngineConfig, size, skip: bool, stream_ready=None):
    """``render_scene(scene, cfg, "fixed", size, skip=skip)``, from the cache when it holds it.

    Returns a :class:`~gbump.model.pipeline.render.RenderResult` with the stream,
    colours, image and the stats co-simulation reports, and whether it came
    from the cache. ``stream_ready``, if given, is called with the stream as
    soon as it exists (before the model's colours are computed or loaded).
    """
    key = cache.digest(scene_key(scene), cfg.digest(), tuple(size), bool(skip), _model_code())
    told = []

    def tell(stream):
        # Once: a render after a cache entry that went missing halfway has the same stream.
        if stream_ready is not None and not told:
            told.append(stream)
            stream_ready(stream)

    cached = _cached_render(key, cfg, size, tell)
    if cached is not None:
        return cached, True
    from gbump.model.pipeline.render import render_scene

    render = render_scene(scene, cfg, "fixed", size, skip=skip, stream_ready=tell)
    s = render.stream
    stats = {name: render.stats[name] for name in _STATS if name in render.stats}
    _STREAMS.store(key, {
        "triangles": s.triangles, "fragments": s.fragments, "power_tables": s.power_tables,
        "palette": np.zeros(0, np.int64) if s.palette is None else np.asarray(s.palette),
        "image": render.image, "colors": render.colors, "background": render.background,
        "stats": np.frombuffer(json.dumps(stats).encode(), np.uint8)})
    return render, False


def _cached_render(key, cfg: EngineConfig, size, stream_ready):
    """The render kept under ``key``, or None. The stream is read first and handed to
    ``stream_ready``; the rest, and the render's module, are read while the stream is simulated."""
    entry = _STREAMS.load(key, _STREAM_ARRAYS)
    if entry is None:
        return None
    stream = FragmentStream(cfg, entry["triangles"], entry["fragments"], entry["power_tables"],
                            entry["palette"] if entry["palette"].size else None)
    stream_ready(stream)
    rest = _STREAMS.load(key, _RENDER_ARRAYS)
    if rest is None:
        return None
    from gbump.model.pipeline.render import RenderResult

    stats = json.loads(bytes(rest["stats"]).decode())
    xy = (stream.fragments["x"], stream.fragments["y"])
    return RenderResult("fixed", tuple(size), rest["image"], stream, None, rest["colors"], rest["background"],
                        cfg.color_max, stats, {}, xy)
