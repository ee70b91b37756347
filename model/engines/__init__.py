"""The bump engines the paper surveys (section 3), as per-pixel float models.

Each engine is a small module with an :class:`~.base.Engine`: how it forms
the perturbed normal and the light vectors from the rasterizer's
per-fragment attributes (:mod:`.attributes`), and its documented
arithmetic per fragment (:mod:`.ops`). ``ENGINES`` holds them by name;
:func:`render_engine` renders a :class:`~gbump.model.pipeline.render.Frame` with one
of them. The Gouraud bump engine itself renders through
``gbump.model.pipeline.render`` (its ``fixed`` and ``float`` modes); its cost is
:func:`.gouraud.gouraud_ops`. ``docs/engines.md`` describes each engine.

The engines' modules load when ``ENGINES`` (or ``Engine``, ``FragmentAttributes``)
is first used: ``ENGINE_NAMES`` comes from ``engines.toml`` alone, so a command
that only needs the names (``gbump render``'s options) does not load them.
"""

from __future__ import annotations

import importlib
import time
from functools import cache
from pathlib import Path

from gbump.model.errors import GbumpError
from gbump.model.toml_cache import parse_toml

__all__ = ["ENGINES", "ENGINE_NAMES", "GOURAUD", "Engine", "FragmentAttributes", "render_engine", "descriptions"]


@cache
def descriptions() -> dict:
    """``engines.toml``: each surveyed engine's description by name, in the survey's order."""
    path = Path(__file__).with_name("engines.toml")   # as builtin.py's scenes
    return parse_toml(path.read_text(), str(path), GbumpError)


# The surveyed engines in engines.toml's order; each is the module of its name, '-' written '_'.
_SURVEYED = tuple(descriptions())

# The Gouraud bump engine's name, given here rather than by gouraud.py: that module (its cost
# and the ops it counts with) loads only for a comparison, not for ``gbump render``'s options.
GOURAUD = "gouraud"

# What ``gbump render --engine`` accepts: the Gouraud bump engine first (the default).
ENGINE_NAMES = (GOURAUD, *_SURVEYED)

# The names this package gives on first use, and the module each comes from.
_LAZY = {"Engine": "base", "FragmentAttributes": "attributes"}


def __getattr__(name: str):
    if name == "ENGINES":
        return _engines()
    if name in _LAZY:
        return getattr(_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@cache
def _engines() -> dict:
    return {engine: _module(engine.replace("-", "_")).ENGINE for engine in _SURVEYED}


def _module(name: str):
    return importlib.import_module(f"{__name__}.{name}")


def render_engine(frame, name: str, attrs=None):
    """Render ``frame`` with the surveyed engine ``name``: a float :class:`RenderResult`.

    ``attrs``, if given, are the frame's attributes already gathered (a
    :class:`FragmentAttributes`; several engines on one frame share them).
    """
    import numpy as np

    from gbump.model.engines.attributes import FragmentAttributes
    from gbump.model.engines.base import engine_colors
    from gbump.model.pipeline.render import RenderResult, compose

    engines = _engines()
    if name not in engines:
        raise ValueError(f"engine must be one of {', '.join(engines)}, not {name!r}")
    timings = dict(frame.timings)
    start = time.perf_counter()
    attrs = attrs if attrs is not None else FragmentAttributes(frame)
    colors = engine_colors(engines[name], attrs)
    timings["fragment"] = time.perf_counter() - start
    background = np.asarray(frame.prepared.scene.background, dtype=np.float64)
    xy = (frame.fragments.x, frame.fragments.y)
    start = time.perf_counter()
    image = compose(frame.size, *xy, colors, background)
    timings["compose"] = time.perf_counter() - start
    timings["frame"] = sum(v for k, v in timings.items() if k != "assets")
    return RenderResult(name, frame.size, image, None, None, colors, background, frame.cfg.color_max,
                        dict(frame.stats), timings, xy)
