"""One scene through every engine: error against ``ideal`` beside the arithmetic each needs.

``compare_engines`` rasterizes the scene once and renders it with the
Gouraud bump engine (``fixed``, the hardware, and ``float``, its algorithm
without quantization) and with every surveyed engine, measures each image
against the ``ideal`` rendering and pairs it with the engine's documented
cost per fragment (``ops``). ``format_table`` writes the table that
``gbump compare`` prints and ``docs/engines.md`` shows.
"""

from __future__ import annotations

import math
import time

from gbump.model.metrics import compare_images
from gbump.model.pipeline.render import RenderResult, build_frame, render_frame
from gbump.model.engines import ENGINES, FragmentAttributes, render_engine
from gbump.model.engines.gouraud import NAME as GOURAUD, TITLE as GOURAUD_TITLE, gouraud_ops
from gbump.model.engines.ops import Ops
from gbump.model.values import value

__all__ = ["EngineRow", "Comparison", "compare_engines", "format_table", "ops_table", "ops_breakdown"]


@value(frozen=False)
class EngineRow:
    """One engine's line: its rendering, metrics against ideal and cost."""

    name: str
    title: str
    result: RenderResult
    metrics: dict
    ops: Ops
    other_lights: str
    state: str
    seconds: float

    def as_dict(self, lights: int) -> dict:
        metrics = {k: (None if isinstance(v, float) and math.isinf(v) else v) for k, v in self.metrics.items()}
        return {"engine": self.name, "title": self.title, **metrics,
                "per_fragment": self.ops.per_fragment.as_dict(), "per_light": self.ops.per_light.as_dict(),
                "total": self.ops.total(lights).as_dict(), "other_lights": self.other_lights,
                "state": self.state, "seconds": round(self.seconds, 6)}


@value(frozen=False)
class Comparison:
    scene: str
    size: tuple
    lights: int
    ideal: RenderResult
    rows: list

    def as_dict(self) -> dict:
        return {"scene": self.scene, "size": list(self.size), "bump_lights": self.lights,
                "engines": [row.as_dict(self.lights) for row in self.rows]}


def compare_engines(prepared, size, engines=None) -> Comparison:
    """Every engine (or those named in ``engines``) on one frame of the prepared scene."""
    names = list(ENGINES) if engines is None else list(engines)
    unknown = [n for n in names if n not in ENGINES]
    if unknown:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, not {unknown[0]!r}")
    frame = build_frame(prepared, size=size)
    ideal = render_frame(frame, "ideal")
    rows = []
    ops = gouraud_ops(frame.cfg)
    for mode in ("fixed", "float"):
        start = time.perf_counter()
        result = render_frame(frame, mode)
        rows.append(_row(f"{GOURAUD} ({mode})", f"{GOURAUD_TITLE}, {mode}", result, ideal, ops, "gouraud",
                         "per triangle: L, H in bump space", time.perf_counter() - start))
    attrs = FragmentAttributes(frame)
    for name in names:
        engine = ENGINES[name]
        start = time.perf_counter()
        result = render_engine(frame, name, attrs)
        rows.append(_row(name, engine.title, result, ideal, engine.ops, engine.other_lights, engine.state,
                         time.perf_counter() - start))
    scene = prepared.scene
    return Comparison(scene.name, tuple(size), len(scene.bump_lights), ideal, rows)


def _row(name, title, result, ideal, ops, other_lights, state, seconds):
    a_max = result.color_max if result.mode == "fixed" else None
    metrics = compare_images(result.image, ideal.image, a_max, None, result.covered())
    return EngineRow(name, title, result, metrics, ops, other_lights, state, seconds)


def _psnr(value: float) -> str:
    if math.isinf(value):
        return "inf"
    return "> 99" if value > 99 else f"{value:.2f}"


def _short(count) -> str:
    return f"{count.mul}/{count.div}/{count.sqrt}/{count.lookup}"


def format_table(comparison: Comparison) -> str:
    """The comparison as a markdown table (costs as multiplies/divides/square roots/look-ups)."""
    n = comparison.lights
    lines = [
        f"{comparison.scene}, {comparison.size[0]}x{comparison.size[1]}, {n} bump light{'s' * (n != 1)}; "
        "error against ideal in 8-bit LSBs over the covered pixels; cost as mul/div/sqrt/lookup",
        "",
        f"| engine | PSNR dB | mean | max | per fragment | per light | total, {n} light{'s' * (n != 1)} "
        "| interpolated | other lights |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in comparison.rows:
        m, ops = row.metrics["covered"], row.ops
        lines.append(
            f"| {row.name} | {_psnr(m['psnr_db'])} | {m['mean_abs_lsb']:.3f} | {m['max_abs_lsb']:.1f} "
            f"| {_short(ops.per_fragment)} | {_short(ops.per_light)} | {_short(ops.total(n))} "
            f"| {ops.total(n).interp} | {row.other_lights} |")
    return "\n".join(lines) + "\n"


def ops_table(cfg=None) -> str:
    """Every engine's documented cost (the Gouraud engine's for ``cfg``, default the paper's) as markdown."""
    from gbump.model.config import EngineConfig

    lines = ["| engine | per fragment | per fragment and light | other lights | outside the fragment loop |",
             "|---|---|---|---|---|"]
    paper = gouraud_ops(cfg or EngineConfig())
    lines.append(f"| {GOURAUD} | {paper.per_fragment.text()} | {paper.per_light.text()} | gouraud "
                 f"| per triangle: L, H in bump space |")
    for engine in ENGINES.values():
        lines.append(f"| {engine.name} | {engine.ops.per_fragment.text()} | {engine.ops.per_light.text()} "
                     f"| {engine.other_lights} | {engine.state} |")
    return "\n".join(lines) + "\n"


def ops_breakdown(cfg=None) -> str:
    """Each engine's cost term by term, one markdown list item per engine."""
    from gbump.model.config import EngineConfig

    def terms(items):
        return "; ".join(f"{label} ({count.text()})" for label, count in items) or "nothing"

    entries = [(GOURAUD, gouraud_ops(cfg or EngineConfig()))] + [(e.name, e.ops) for e in ENGINES.values()]
    return "".join(f"- **{name}**: per fragment: {terms(ops.fragment_terms)}. "
                   f"Per fragment and light: {terms(ops.light_terms)}.\n" for name, ops in entries)
