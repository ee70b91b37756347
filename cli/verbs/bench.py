"""``gbump bench``: run time against error over a sweep of engine configurations."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from gbump.model.progress import task

from gbump.common import add_executor_options, parse_size, positive_int

NAME = "bench"
HELP = ("benchmark a sweep of configurations on the built-in scenes: error against float and ideal, "
        "model time, RTL cycles, co-simulation time, gates, what skipping saves, the llvmpipe peer")


def _positive(text):
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, not {text!r}")
    return value


def add_arguments(parser):
    parser.add_argument("-o", "--out", required=True, metavar="DIR",
                        help="output directory: bench.csv, summary.csv, skips.csv, bench.md, bench.json, "
                             "pareto_gates.png, pareto_time.png")
    parser.add_argument("--quick", action="store_true",
                        help="a small sweep (3 configurations, 2 scenes, small frames): about a minute")
    parser.add_argument("--points", metavar="NAMES",
                        help="comma-separated configurations of the sweep to run (default: all of it)")
    parser.add_argument("--scenes", metavar="NAMES",
                        help="comma-separated built-in scenes or scene files (default: the paper's six; quick: two)")
    parser.add_argument("--size", type=parse_size, metavar="WxH", help="frame size (default 320x240, quick 96x72)")
    parser.add_argument("--repeat", type=positive_int, metavar="N",
                        help="timed renders per measurement, median (default 3, quick 1)")
    parser.add_argument("--clock-mhz", type=_positive, default=100.0, metavar="MHZ",
                        help="nominal clock for the RTL's frame time (default 100)")
    parser.add_argument("--peer-size", type=positive_int, metavar="N",
                        help="llvmpipe comparison frame, N x N (default 1024, quick 512)")
    parser.add_argument("--no-peer", action="store_true", help="leave out the llvmpipe comparison")
    parser.add_argument("--no-gates", action="store_true", help="leave out the gate counts")
    parser.add_argument("--no-rtl", action="store_true", help="leave out the Verilator co-simulation")
    add_executor_options(parser, "parallel Yosys processes for the gate counts (default 2)")
    parser.add_argument("--json", action="store_true", help="print the whole report as JSON")


def _names(text):
    return tuple(n.strip() for n in text.split(",") if n.strip()) if text else ()


def run(args) -> int:
    from gbump.model.files import output_folder
    from gbump.model.scene.description import load_scene
    from gbump.testbench.bench.sweep import PAPER_SCENES, QUICK_SCENES, BenchOptions, jsonable, run_bench
    from gbump.testbench.bench.points import SWEEPS, select_points

    output_folder(args.out)  # a bad folder fails before the work, not after it
    sweep = "quick" if args.quick else "full"
    points = select_points(SWEEPS[sweep], _names(args.points))
    label = f"{sweep} sweep" + (", selected configurations" if args.points else "")
    scenes = _names(args.scenes) or (QUICK_SCENES if args.quick else PAPER_SCENES)
    for name in scenes:
        load_scene(name)  # an unknown name stops here, before anything is built
    options = BenchOptions(
        points=points, scenes=scenes, size=args.size or ((96, 72) if args.quick else (320, 240)),
        out=Path(args.out), sweep=label, repeat=args.repeat or (1 if args.quick else 3),
        clock_mhz=args.clock_mhz, rtl=not args.no_rtl, gates=not args.no_gates, peer=not args.no_peer,
        peer_size=args.peer_size or (512 if args.quick else 1024), peer_frames=2 if args.quick else 5,
        fast_path_repeat=3 if args.quick else 5, jobs=args.jobs, scheduler=args.scheduler,
        command=_command(args))
    with task("bench") as bar:
        options.progress = lambda text: bar.describe(f"bench: {text}")
        report = run_bench(options)
    if args.json:
        print(json.dumps(jsonable(report), indent=1))
    else:
        print((options.out / "bench.md").read_text(), end="")
        print(f"\nwrote {options.out}/: bench.csv, summary.csv, skips.csv, bench.md, bench.json, pareto_*.png")
    bad = [s["point"] for s in report["summaries"] if not s["equal"]]
    if bad:
        print(f"gbump bench: images differ (skipping on and off, or model and RTL) for {', '.join(bad)}",
              file=sys.stderr)
        return 1
    return 0


def _command(args) -> str:
    """The command line that reproduces this run, for the report."""
    words = ["gbump", "bench"] + (["--quick"] if args.quick else [])
    for flag, value in (("--points", args.points), ("--scenes", args.scenes), ("--repeat", args.repeat),
                        ("--peer-size", args.peer_size)):
        if value:
            words += [flag, str(value)]
    if args.size:
        words += ["--size", f"{args.size[0]}x{args.size[1]}"]
    if args.clock_mhz != 100.0:
        words += ["--clock-mhz", f"{args.clock_mhz:g}"]
    words += [flag for flag, on in (("--no-peer", args.no_peer), ("--no-gates", args.no_gates),
                                    ("--no-rtl", args.no_rtl)) if on]
    return " ".join(words + ["-o", args.out])

