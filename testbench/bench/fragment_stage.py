"""Throughput of the fixed-point fragment stage: fragment-lights per second.

    gbump bench fragment-stage [--fragments N] [--repeats N] [--json]

Draws a random stream (every light slot enabled), then times on it in the same
run the fixed stage (the specification), the NumPy fast stage, the compiled
stage (``model/spec/compiled_stage.py``; the fast stage again where no C
compiler is found, which ``compiled_kernel`` says) and the float stage; reports
fragment-lights per second of each and the fixed stage's cost relative to the
float one.
"""

from __future__ import annotations

import json
import time

from gbump.model.config import EngineConfig
from gbump.model.spec.compiled_stage import fragment_stage_compiled, kernel_available
from gbump.model.spec.fast_stage import fragment_stage_fast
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
    stages = {"fixed": lambda: fragment_stage_fixed(fixed), "fast": lambda: fragment_stage_fast(fixed),
              "compiled": lambda: fragment_stage_compiled(fixed), "float": lambda: fragment_stage_float(floats)}
    seconds = {name: best_of(args.repeats, stage) for name, stage in stages.items()}
    result = {"fragments": args.fragments, "lights": cfg.n_lights, "compiled_kernel": kernel_available()}
    for name, t in seconds.items():
        result[f"{name}_seconds"] = t
        result[f"{name}_fragment_lights_per_second"] = work / t
    result["fixed_over_float_time"] = seconds["fixed"] / seconds["float"]
    result["fixed_over_compiled_time"] = seconds["fixed"] / seconds["compiled"]
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"{args.fragments} fragments x {cfg.n_lights} lights (best of {args.repeats})")
        for name, t in seconds.items():
            print(f"{name + ':':10s}{t:.3f} s  {work / t / 1e6:6.1f} M fragment-lights/s")
        print(f"fixed / float time: {result['fixed_over_float_time']:.2f}; "
              f"fixed / compiled time: {result['fixed_over_compiled_time']:.1f}"
              + ("" if result["compiled_kernel"] else " (no C compiler: the compiled stage ran in NumPy)"))
    return 0
