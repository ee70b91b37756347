"""The bump engines the paper surveys (section 3), as per-pixel float models.

Each engine is a small module with an :class:`~.base.Engine`: how it forms
the perturbed normal and the light vectors from the rasterizer's
per-fragment attributes (:mod:`.attributes`), and its documented
arithmetic per fragment (:mod:`.ops`). ``ENGINES`` holds them by name;
:func:`render_engine` renders a :class:`~gbump.model.pipeline.render.Frame` with one
of them. The Gouraud bump engine itself renders through
``gbump.model.pipeline.render`` (its ``fixed`` and ``float`` modes); its cost is
:func:`.gouraud.gouraud_ops`. ``docs/engines.md`` describes each engine.
"""

from __future__ import annotations

import time

import numpy as np

from gbump.model.engines import blinn, d3d6, harmony, sgi, texram, visa, visa_quaternion
from gbump.model.engines.attributes import FragmentAttributes
from gbump.model.engines.base import Engine, engine_colors
from gbump.model.engines.gouraud import NAME as GOURAUD

__all__ = ["ENGINES", "ENGINE_NAMES", "GOURAUD", "Engine", "FragmentAttributes", "render_engine"]

ENGINES: dict[str, Engine] = {e.name: e for e in (
    blinn.ENGINE, texram.ENGINE, visa.ENGINE, visa_quaternion.ENGINE, d3d6.ENGINE, sgi.ENGINE, harmony.ENGINE)}

# What ``gbump render --engine`` accepts: the Gouraud bump engine first (the default).
ENGINE_NAMES = (GOURAUD, *ENGINES)


def render_engine(frame, name: str, attrs: FragmentAttributes | None = None):
    """Render ``frame`` with the surveyed engine ``name``: a float :class:`RenderResult`.

    ``attrs``, if given, are the frame's attributes already gathered (several
    engines on one frame share them).
    """
    from gbump.model.pipeline.render import RenderResult, compose

    if name not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, not {name!r}")
    timings = dict(frame.timings)
    start = time.perf_counter()
    attrs = attrs if attrs is not None else FragmentAttributes(frame)
    colors = engine_colors(ENGINES[name], attrs)
    timings["fragment"] = time.perf_counter() - start
    background = np.asarray(frame.prepared.scene.background, dtype=np.float64)
    xy = (frame.fragments.x, frame.fragments.y)
    start = time.perf_counter()
    image = compose(frame.size, *xy, colors, background)
    timings["compose"] = time.perf_counter() - start
    timings["frame"] = sum(v for k, v in timings.items() if k != "assets")
    return RenderResult(name, frame.size, image, None, None, colors, background, frame.cfg.color_max,
                        dict(frame.stats), timings, xy)
