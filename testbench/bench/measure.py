"""The measurements of ``gbump bench``, for one configuration on one scene.

:func:`measure_point` renders the scene in the three modes, times the fixed
render with skipping on and off (median of ``repeat`` runs, interleaved), and
runs both fixed streams on the Verilator engine: error against ``float``
(quantization) and ``ideal`` (the algorithm), model seconds, RTL cycles,
co-simulation seconds, what skipping saved, and whether every image agreed.
:func:`measure_fast_paths` times the fragment stage with each of its
shortcuts left out, to say what each one saves. Times are wall seconds on
this machine, only ever compared within one run.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from gbump.model.spec.fast_stage import FAST_PATHS, fast_path_work, fragment_stage_fast
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.frame_bounds import frame_error_bound
from gbump.model.skip.frame import light_cycles
from gbump.model.metrics import compare_images
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import build_frame, render_frame

from gbump.testbench.bench.points import FIELDS, BenchPoint, check_fits, point_scene

__all__ = ["measure_point", "measure_fast_paths", "cosim_run"]


def _render(prepared, size, skip):
    frame = build_frame(prepared, size=size)
    return frame, render_frame(frame, "fixed", skip=skip)


def cosim_run(engine, render) -> dict:
    """One co-simulation of ``render``'s stream: cycles, seconds (run, rebuild, compare), equality."""
    start = time.perf_counter()
    result = engine.run(render.stream)
    equal = bool(np.array_equal(render.recompose(result.colors), render.image))
    return {"cycles": result.cycles, "seconds": time.perf_counter() - start, "equal": equal,
            "colors_out": result.counters["colors_out"]}


def _errors(prefix, fixed, other):
    m = compare_images(fixed.image, other.image, fixed.color_max, None, fixed.covered())
    c = m["covered"]
    return {f"psnr_{prefix}": m["psnr_db"], f"max_{prefix}": m["max_abs_lsb"], f"mean_{prefix}": m["mean_abs_lsb"],
            f"covered_psnr_{prefix}": c["psnr_db"], f"covered_max_{prefix}": c["max_abs_lsb"],
            f"covered_mean_{prefix}": c["mean_abs_lsb"]}


def measure_point(point: BenchPoint, scene_name: str, scene, size, engine, repeat: int = 1,
                  clock_hz: float = 100e6) -> dict:
    """One row of the benchmark (see the module's docstring); ``engine`` may be None (no RTL)."""
    check_fits(scene, point)
    cfg = point.cfg
    start = time.perf_counter()
    prepared = prepare_scene(point_scene(scene, point), cfg)
    assets = time.perf_counter() - start
    runs = {True: [], False: []}
    for _ in range(max(repeat, 1)):
        for skip in (False, True):
            runs[skip].append(_render(prepared, size, skip))
    frame, fixed = runs[True][-1]
    reference = runs[False][-1][1]
    row = {"point": point.name, "scene": scene_name, "width": size[0], "height": size[1],
           **{name: getattr(cfg, name) for name in FIELDS}, "bump_filter": point.bump_filter,
           "fragments": fixed.stats["fragments"], "triangles_drawn": fixed.stats["drawn"],
           "assets_s": assets}
    row.update(_errors("float", fixed, render_frame(frame, "float")))
    row.update(_errors("ideal", fixed, render_frame(frame, "ideal")))
    row["bound_float"] = frame_error_bound(cfg, prepared.scene, frame.stats["dda_max_steps"]) * 255 / cfg.color_max
    for suffix, skip in (("", True), ("_no_skip", False)):
        row[f"model_ms{suffix}"] = 1e3 * statistics.median(r.timings["frame"] for _, r in runs[skip])
        row[f"fragment_ms{suffix}"] = 1e3 * statistics.median(r.timings["fragment"] for _, r in runs[skip])
    row["model_equal"] = bool(np.array_equal(fixed.image, reference.image))
    row.update(_skip_columns(fixed, reference))
    if engine is not None:
        on, off = cosim_run(engine, fixed), cosim_run(engine, reference)
        row.update({"rtl_cycles": on["cycles"], "rtl_cycles_no_skip": off["cycles"],
                    "frame_us": on["cycles"] / clock_hz * 1e6,
                    "cosim_s": on["seconds"], "cosim_s_no_skip": off["seconds"],
                    "rtl_equal": on["equal"] and off["equal"],
                    "fragments_out": on["colors_out"]})
    return row


def _skip_columns(fixed, reference) -> dict:
    skip = fixed.stats["skip"]
    work = fast_path_work(fixed.stream)
    return {
        "light_cycles": light_cycles(fixed.stream), "light_cycles_no_skip": light_cycles(reference.stream),
        "slots_disabled": skip["light_culling"].get("light_slots_disabled", 0),
        "unperturbed_fragments": skip.get("unperturbed", {}).get("fragments", 0),
        "ops_specification": work["specification"], "ops_saved_enabled_only": work["enabled_only"],
        "ops_saved_black_colour": work["black_colour"],
        "triangles_offscreen": skip["triangles"]["offscreen"], "triangles_culled": skip["triangles"]["culled"],
    }


def measure_fast_paths(point: BenchPoint, scene, size, repeat: int = 5) -> dict:
    """What the fragment stage's shortcuts save on one frame.

    ``ms``: milliseconds (median of ``repeat``) of the specification before and
    after light culling, of the fast stage, and of the fast stage without each
    of its shortcuts (``without_<path>``); ``work``: the fragment-light
    operations each leaves out (``fast_path_work``).
    """
    prepared = prepare_scene(point_scene(scene, point), point.cfg)
    frame = build_frame(prepared, size=size)
    culled = render_frame(frame, "fixed", skip=True).stream
    reference = render_frame(frame, "fixed").stream
    cases = {"specification": lambda: fragment_stage_fixed(reference, {}),
             "specification_culled": lambda: fragment_stage_fixed(culled, {}),
             "fast": lambda: fragment_stage_fast(culled, {})}
    for path in FAST_PATHS:
        rest = tuple(p for p in FAST_PATHS if p != path)
        cases[f"without_{path}"] = lambda rest=rest: fragment_stage_fast(culled, {}, rest)
    times = {name: [] for name in cases}
    for _ in range(max(repeat, 1)):
        for name, case in cases.items():
            start = time.perf_counter()
            case()
            times[name].append(time.perf_counter() - start)
    return {"ms": {name: 1e3 * statistics.median(values) for name, values in times.items()},
            "work": fast_path_work(culled)}
