"""Co-simulation throughput: fragment-light cycles per second, Verilator and pysim.

    gbump bench cosim [--scene bench-torus] [--size 1024x1024]
                                          [--small 48x48] [--json]

Renders the scene with the model (``fixed``), then co-simulates its stream on
the Verilator engine: packing, the compiled run, unpacking, rebuilding the
frame and comparing it, all timed together (the model's render and the build
are reported apart). A fragment-light cycle is one enabled light of one
fragment in the blending unit (one for a fragment without a light). Then a
small frame of the same scene runs on both engines in the same process,
and the report gives their throughput ratio on it (where Verilator's fixed
cost per call weighs) and the full frame's Verilator throughput over pysim's.
"""

from __future__ import annotations

import json
import time

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.pipeline.render import render_scene
from gbump.model.scene.description import load_scene

from gbump.testbench.simulation.cosim import make_engine
from gbump.testbench.simulation.verilator.build import build


def light_cycles(stream) -> int:
    """Σ max(1, enabled lights) over the fragments, as the model's stage counts them."""
    stats: dict = {}
    fragment_stage_fixed(stream, stats)
    used = stats["lights_enabled"]
    return int(used[0] + sum(k * n for k, n in enumerate(used)))


def cosim_throughput(engine, render) -> dict:
    """Time one co-simulation of ``render``'s stream on ``engine``: run, rebuild, compare."""
    start = time.perf_counter()
    result = engine.run(render.stream)
    equal = bool(np.array_equal(render.recompose(result.colors), render.image))
    seconds = time.perf_counter() - start
    work = light_cycles(render.stream)
    return {"engine": engine.name, "fragments": len(render.stream.fragments), "light_cycles": work,
            "cycles": result.cycles, "seconds": seconds, "equal": equal,
            "light_cycles_per_second": work / seconds}


def run(args) -> int:
    """``gbump bench cosim``: ``args.scene``, ``args.size``, ``args.small``, ``args.json``."""
    cfg = EngineConfig()
    scene = load_scene(args.scene)

    start = time.perf_counter()
    compiled = build(cfg)
    build_seconds = time.perf_counter() - start
    verilator = make_engine("verilator", cfg)
    pysim = make_engine("pysim", cfg)

    start = time.perf_counter()
    big = render_scene(scene, cfg, "fixed", args.size)
    render_seconds = time.perf_counter() - start
    full = cosim_throughput(verilator, big)

    small = render_scene(scene, cfg, "fixed", args.small)
    small_verilator = cosim_throughput(verilator, small)
    small_pysim = cosim_throughput(pysim, small)
    report = {
        "scene": args.scene, "lights": cfg.n_lights,
        "build": {"seconds": compiled.seconds, "cached": compiled.cached, "this_run_seconds": build_seconds},
        "model_render_seconds": render_seconds,
        "verilator": {"size": list(args.size), **full},
        "small": {"size": list(args.small), "verilator": small_verilator, "pysim": small_pysim,
                  "verilator_over_pysim": small_verilator["light_cycles_per_second"]
                  / small_pysim["light_cycles_per_second"]},
        "full_frame_verilator_over_pysim": full["light_cycles_per_second"] / small_pysim["light_cycles_per_second"],
        "goal_light_cycles_per_second": 1_000_000,
    }
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        _print(report)
    return 0 if full["equal"] and small_verilator["equal"] and small_pysim["equal"] else 1


def _print(r):
    v, s = r["verilator"], r["small"]
    b = r["build"]
    print(f"{r['scene']} {v['size'][0]}x{v['size'][1]}, {r['lights']} lights: {v['fragments']} fragments, "
          f"{v['light_cycles']} fragment-light cycles, {v['cycles']} clock cycles")
    print(f"  verilator: {v['seconds']:.3f} s = {v['light_cycles_per_second'] / 1e6:.2f} M fragment-light cycles/s "
          f"(goal 1.00), frames {'equal' if v['equal'] else 'DIFFER'}")
    print(f"  build: {b['seconds']:.1f} s ({'cached, compiled earlier' if b['cached'] else 'compiled in this run'}); "
          f"model render {r['model_render_seconds']:.2f} s")
    sv, sp = s["verilator"], s["pysim"]
    print(f"  {s['size'][0]}x{s['size'][1]} ({sv['light_cycles']} fragment-light cycles): "
          f"pysim {sp['light_cycles_per_second']:.0f}/s, verilator {sv['light_cycles_per_second']:.0f}/s, "
          f"ratio {s['verilator_over_pysim']:.0f}x; full-frame verilator over pysim "
          f"{r['full_frame_verilator_over_pysim']:.0f}x")

