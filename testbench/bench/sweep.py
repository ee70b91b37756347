"""``gbump bench``: run time against error over a sweep of configurations, in one run.

:func:`run_bench` goes in phases, so that nothing else competes with the
timed work: gate counts (Yosys, ``--jobs`` at a time, cached), Verilator
builds (cached), then per scene and configuration the measurements of
:mod:`bench_measure`, then the fragment stage's shortcuts on the default
configuration, then the llvmpipe peer on ``bench-torus``. It writes
``bench.csv`` (a row per configuration and scene), ``summary.csv``,
``skips.csv``, ``bench.md``, ``bench.json`` and two plots of the Pareto
fronts, ``pareto_gates.png`` and ``pareto_time.png``.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

from gbump.model.config import EngineConfig
from gbump.model.files import output_folder, write_json, write_text
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import render_scene
from gbump.model.scene.description import load_scene

from gbump.testbench.executor import Executor
from gbump.testbench.bench.measure import measure_fast_paths, measure_point
from gbump.testbench.bench.points import check_fits
from gbump.testbench.bench.report import FRONTS, markdown, pareto_front, plot_fronts, summarize, write_csv

__all__ = ["BenchOptions", "run_bench", "PAPER_SCENES", "QUICK_SCENES", "peer_comparison", "jsonable"]

PAPER_SCENES = ("torus-spheres", "sphere-bricks", "cylinder-smooth", "teapot-mexican-hat", "flat-artifact",
                "checker-highlights")
QUICK_SCENES = ("torus-spheres", "sphere-bricks")


@dataclass
class BenchOptions:
    """What one benchmark run measures (see ``gbump bench --help``)."""

    points: tuple
    scenes: tuple
    size: tuple
    out: Path
    sweep: str = "full"
    repeat: int = 1
    clock_mhz: float = 100.0
    rtl: bool = True
    gates: bool = True
    peer: bool = True
    peer_size: int = 1024
    peer_frames: int = 3
    fast_path_repeat: int = 5
    jobs: int = 2
    scheduler: str | None = None
    command: str = ""
    progress: object = None


def _say(options, text):
    if options.progress is not None:
        options.progress(text)


def _flat_gates(cfg) -> dict:
    from gbump.testbench.gates.estimate import gate_report

    report = gate_report(cfg, flows=("flat",), jobs=1)
    return {"ge": report.total.ge, "ram_bits": report.total.ram_bits}


def _gate_counts(options) -> dict:
    with Executor(options.jobs, options.scheduler) as executor:
        counts = executor.map(_flat_gates, [point.cfg for point in options.points])
    return {point.name: count for point, count in zip(options.points, counts)}


def _engines(options) -> dict:
    from gbump.testbench.simulation.verilator.engine import VerilatorEngine

    engines, by_cfg = {}, {}
    for point in options.points:
        if point.cfg not in by_cfg:
            _say(options, f"verilator build: {point.name}")
            by_cfg[point.cfg] = VerilatorEngine(point.cfg)
        engines[point.name] = by_cfg[point.cfg]
    return engines


def peer_comparison(size: int, frames: int, peer=None) -> dict:
    """The model against Mesa llvmpipe on ``bench-torus`` at size × size, peer timed before and after;
    ``peer`` is the peer script (default: ``bench.render.default_peer()``)."""
    from gbump.testbench.bench.render import default_peer, run_peer

    peer = peer or default_peer()
    before, note = run_peer(peer, size)
    if before is None:
        return {"skipped": note, "size": size}
    cfg = EngineConfig()
    prepared = prepare_scene(load_scene("bench-torus"), cfg)
    render_scene(prepared, cfg, "fixed", (size, size), skip=True)  # warm-up, as the peer's first frame
    times = {True: [], False: []}
    result = None
    for _ in range(max(frames, 1)):
        for skip in (True, False):
            result = render_scene(prepared, cfg, "fixed", (size, size), skip=skip)
            times[skip].append(result.timings["frame"])
    after, _ = run_peer(peer, size)
    runs = [t for t in (before, after) if t is not None]
    peer_ms = statistics.mean(runs)
    model = {"frame_ms": 1e3 * statistics.median(times[True]), "frame_ms_no_skip": 1e3 * statistics.median(times[False]),
             "fragments": result.stats["fragments"]}
    return {"size": size, "model": model, "peer_ms": peer_ms, "runs_ms": runs, "info": note,
            "ratio": model["frame_ms"] / peer_ms, "ratio_no_skip": model["frame_ms_no_skip"] / peer_ms}


def run_bench(options: BenchOptions) -> dict:
    """Measure, write the outputs into ``options.out``, return the whole report."""
    started = time.perf_counter()
    scenes = {name: load_scene(name) for name in options.scenes}
    for scene in scenes.values():
        for point in options.points:
            check_fits(scene, point)
    output_folder(options.out)
    gates = {}
    if options.gates:
        _say(options, f"gate counts of {len(options.points)} configurations")
        gates = _gate_counts(options)
    engines = _engines(options) if options.rtl else {}
    rows = []
    for scene_name, scene in scenes.items():
        for point in options.points:
            _say(options, f"measure {point.name} on {scene_name}")
            row = measure_point(point, scene_name, scene, options.size, engines.get(point.name),
                                options.repeat, options.clock_mhz * 1e6)
            row.update(gates.get(point.name, {}))
            rows.append(row)
    base = options.points[0]
    fast_paths = {}
    for scene_name, scene in scenes.items():
        _say(options, f"fast paths on {scene_name}")
        fast_paths[scene_name] = measure_fast_paths(base, scene, options.size, options.fast_path_repeat)
    peer = None
    if options.peer:
        _say(options, f"llvmpipe peer at {options.peer_size}x{options.peer_size}")
        peer = peer_comparison(options.peer_size, options.peer_frames)
    summaries = summarize(rows)
    fronts = {name: [s["point"] for s in pareto_front(summaries, cost, error)] for name, cost, error in FRONTS}
    skip_rows = [r for r in rows if r["point"] == base.name]
    meta = {"sweep": options.sweep, "command": options.command, "scenes": list(options.scenes),
            "size": list(options.size), "repeat": options.repeat, "clock_mhz": options.clock_mhz,
            "seconds": time.perf_counter() - started}
    report = {"meta": meta, "rows": rows, "summaries": summaries, "fronts": fronts, "fast_paths": fast_paths,
              "peer": peer}
    _write(options, report, skip_rows)
    report["meta"]["seconds"] = time.perf_counter() - started
    return report


def _write(options, report, skip_rows) -> None:
    out = options.out
    write_csv(out / "bench.csv", report["rows"])
    write_csv(out / "summary.csv", report["summaries"])
    write_csv(out / "skips.csv", skip_rows)
    if any("ge" in s for s in report["summaries"]):
        plot_fronts(out / "pareto_gates.png", report["summaries"], "ge", "gate equivalents (NAND2)")
    plot_fronts(out / "pareto_time.png", report["summaries"], "model_ms", "model render time per frame, ms (mean over scenes)")
    text = markdown(report["meta"], report["summaries"], report["rows"], report["fronts"], skip_rows,
                    report["fast_paths"], report["peer"])
    write_text(out / "bench.md", text)
    write_json(out / "bench.json", jsonable(report), indent=1)


def jsonable(value):
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and math.isinf(value):
        return None
    return value
