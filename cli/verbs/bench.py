"""``gbump bench``: run time against error over a sweep of engine configurations, and the single benchmarks.

``gbump bench -o DIR [--quick]`` runs the sweep; ``gbump bench NAME`` runs one
of the benchmarks of ``testbench/bench/`` (:data:`BENCHES`).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

from gbump.model.errors import GbumpError
from gbump.model.progress import task

from gbump.common import add_config_option, add_executor_options, config_from_args, parse_size, positive_int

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


def _fragment_stage(p):
    p.add_argument("--fragments", type=positive_int, default=1_000_000, metavar="N",
                   help="fragments of the random stream (default 1000000)")
    p.add_argument("--repeats", type=positive_int, default=3, metavar="N", help="timed runs, best of (default 3)")


def _cosim(p):
    p.add_argument("--scene", default="bench-torus", help="built-in scene or scene file (default bench-torus)")
    p.add_argument("--size", type=parse_size, default=(1024, 1024), metavar="WxH", help="the Verilator frame")
    p.add_argument("--small", type=parse_size, default=(48, 48), metavar="WxH", help="the frame both engines run")


def _patterns(text):
    from gbump.model.scene.heightfield import PATTERNS
    patterns = [v.strip() for v in text.split(",") if v.strip()]
    made = [p for p in PATTERNS if p not in ("image", "cylinder")]
    bad = [p for p in patterns if p not in made]
    if bad:
        raise argparse.ArgumentTypeError(f"pattern must be one of {', '.join(made)}, not {bad[0]!r}")
    return patterns


def _sizes(text):
    sizes = [parse_size(f"{v}x{v}")[0] for v in text.split(",") if v.strip()]
    if not sizes:
        raise argparse.ArgumentTypeError(f"sizes must be comma-separated integers, not {text!r}")
    return sizes


def _render(p):
    p.add_argument("--size", type=positive_int, default=1024, metavar="N", help="frame N x N (default 1024)")
    p.add_argument("--frames", type=positive_int, default=5, metavar="N", help="timed frames of the model (median)")
    p.add_argument("--memory", type=_sizes, default=[1024, 4096, 8192], metavar="SIZES",
                   help="frame sizes whose peak memory is measured (default 1024,4096,8192)")
    p.add_argument("--no-cosim", action="store_true", help="leave out the co-simulation")
    p.add_argument("--palette", type=_patterns, default=["sphere-caps"], metavar="PATTERNS",
                   help="bump patterns whose 4096² palette build is timed (default sphere-caps; none: '')")
    p.add_argument("--peer", type=Path, metavar="FILE",
                   help="the llvmpipe peer script (default: $GBUMP_PEER, or shared/peers/ above the checkout)")


def _vectors(p):
    p.add_argument("--size", type=parse_size, default=(320, 240), metavar="WxH")
    p.add_argument("--scenes", metavar="A,B", help="scenes (default: every built-in figure scene)")
    add_config_option(p)
    p.add_argument("--gates", action="store_true", help="synthesize each configuration's RTL")


def _simulators(p):
    p.add_argument("--scene", default="teapot-mexican-hat")
    p.add_argument("--size", type=parse_size, default=(64, 64), metavar="WxH")
    p.add_argument("--stall", type=float, default=0.3, metavar="P", help="stall probability on both sides")
    p.add_argument("--seed", type=int, default=1)


# name: (module of testbench/bench, its arguments (None: the module's own), whether its run takes the
# engine configuration)
BENCHES = {
    "fragment-stage": ("fragment_stage", _fragment_stage, False),
    "cosim": ("cosim", _cosim, False),
    "render": ("render", _render, False),
    "vectors": ("vectors", _vectors, True),
    "simulators": ("simulators", _simulators, False),
    "bounds": ("bounds", None, False),
    "stages": ("stages", None, True),
}


def add_arguments(parser):
    benches = parser.add_subparsers(dest="bench", metavar="BENCH",
                                    help=f"one benchmark instead of the sweep: {', '.join(BENCHES)}")
    for name, (module, arguments, _) in BENCHES.items():
        doc = importlib.import_module(f"gbump.testbench.bench.{module}").__doc__
        p = benches.add_parser(name, help=doc.splitlines()[0], description=doc.split("\n\n")[0])
        # A benchmark without arguments here declares its own (``add_arguments``).
        (arguments or importlib.import_module(f"gbump.testbench.bench.{module}").add_arguments)(p)
        p.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("-o", "--out", metavar="DIR",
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
    if args.bench:
        module_name, _, configured = BENCHES[args.bench]
        module = importlib.import_module(f"gbump.testbench.bench.{module_name}")
        return module.run(args, config_from_args(args)) if configured else module.run(args)
    if not args.out:
        raise GbumpError(f"the sweep needs -o DIR (or name one benchmark: {', '.join(BENCHES)})")
    return _sweep(args)


def _sweep(args) -> int:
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

