"""The exhaustive stage checks: every stage function of the blending unit through Verilator (docs/verification.md).

    gbump bench stages [--config FILE | --preset NAME] [--reduced] [--random N] [--json]

Compiles every stage function of ``hdl/stages.py`` of the configuration
(``--reduced``: the reduced one of ``testbench/simulation/stage_checks.py``)
into one circuit and checks each against its namesake model function on
every input combination (24 input bits or fewer) or on every corner and
``--random`` random vectors. Per stage: input bits, how it was driven, the
vectors checked, mismatches and seconds. Exits 1 on any mismatch.
"""

from __future__ import annotations

import json
import time

from gbump.common import add_config_option, positive_int
from gbump.testbench.simulation.stage_checks import RANDOM, REDUCED, run_checks

__all__ = ["run", "add_arguments"]


def add_arguments(p):
    add_config_option(p)
    p.add_argument("--reduced", action="store_true", help="the reduced configuration of the exhaustive checks")
    p.add_argument("--random", type=positive_int, default=RANDOM, metavar="N",
                   help=f"random vectors of a stage too wide to enumerate (default {RANDOM})")


def run(args, cfg) -> int:
    """``gbump bench stages``: the table (Markdown) or ``--json``."""
    cfg = REDUCED if args.reduced else cfg
    start = time.perf_counter()
    results, build = run_checks(cfg, random=args.random)
    rows = [r.row() for r in results]
    bad = [r for r in results if r.mismatches]
    if args.json:
        print(json.dumps({"config": cfg.digest(), "build_seconds": round(build, 1),
                          "seconds": round(time.perf_counter() - start, 1), "rows": rows,
                          "first_mismatches": [r.first for r in bad]}, indent=1))
    else:
        print("| stage | input bits | driven | vectors checked | mismatches | seconds |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['stage']} | {r['input_bits']} | {r['how']} | {r['vectors']:,} | {r['mismatches']} "
                  f"| {r['seconds']:.1f} |")
        print(f"\nconfiguration {cfg.digest()}: build {build:.0f} s (0: cached), all {time.perf_counter() - start:.0f} s")
        for r in bad:
            print(f"{r.stage} {r.label}: first mismatch {r.first}")
    return 1 if bad else 0
