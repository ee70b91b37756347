"""Throughput of the fixed-point fragment stage: fragment-lights per second.

    gbump bench fragment-stage [--fragments N] [--repeats N] [--json]

Draws a random stream (every light slot enabled), then times the fixed and the
float stage on it in the same run; reports fragment-lights per second and the
fixed stage's cost relative to the float one.
"""

from __future__ import annotations

import json
import time

from gbump.model.config import EngineConfig
from gbump.model.spec.fragment import fragment_stage_fixed, fragment_stage_float
from gbump.testbench.simulation.stimulus import random_stream


def best_of(repeats, fn):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def run(args) -> int:
    """``gbump bench fragment-stage``: ``args.fragments``, ``args.repeats``, ``args.json``."""
    cfg = EngineConfig(normal_source="direct")
    fixed, floats = random_stream(cfg, args.fragments, 4096, seed=7)
    fixed.triangles["enable"] = (1 << cfg.n_lights) - 1
    floats.triangles["enable"] = fixed.triangles["enable"]
    work = args.fragments * cfg.n_lights
    t_fixed = best_of(args.repeats, lambda: fragment_stage_fixed(fixed))
    t_float = best_of(args.repeats, lambda: fragment_stage_float(floats))
    result = {
        "fragments": args.fragments, "lights": cfg.n_lights,
        "fixed_seconds": t_fixed, "float_seconds": t_float,
        "fixed_fragment_lights_per_second": work / t_fixed,
        "float_fragment_lights_per_second": work / t_float,
        "fixed_over_float_time": t_fixed / t_float,
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"{args.fragments} fragments x {cfg.n_lights} lights (best of {args.repeats})")
        print(f"fixed: {t_fixed:.3f} s  {work / t_fixed / 1e6:.1f} M fragment-lights/s")
        print(f"float: {t_float:.3f} s  {work / t_float / 1e6:.1f} M fragment-lights/s")
        print(f"fixed / float time: {t_fixed / t_float:.2f}")
    return 0
