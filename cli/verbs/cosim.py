"""``gbump cosim``: render a scene with the model and with the RTL, and compare the frames."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from gbump.common import add_config_option, compare_lines, config_from_args, parse_stream_size
from gbump.testbench.simulation.cosim import ENGINES

NAME = "cosim"
HELP = "co-verify: the model's frame and the RTL's frame of a scene must be equal, pixel for pixel"


def add_arguments(parser):
    parser.add_argument("scene", metavar="SCENE", help="a built-in scene name or a scene file (TOML)")
    parser.add_argument("--engine", choices=ENGINES, default="verilator",
                        help="simulation engine (default verilator; pysim, and the cocotb kit's icarus and "
                             "cocotb-verilator, are slow: use small sizes)")
    parser.add_argument("--size", type=parse_stream_size, default=(320, 240), metavar="WxH",
                        help="frame size (default 320x240)")
    add_config_option(parser)
    parser.add_argument("--seed", type=int, default=1, metavar="N",
                        help="seed of the valid/ready stall patterns (default 1)")
    parser.add_argument("--stall", type=_probability, default=0.1, metavar="P",
                        help="stall probability per cycle on input and on output (default 0.1; 0 for none)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--no-skip", action="store_true",
                        help="turn off the lossless skips (per-triangle light culling, the model's shortcuts)")
    parser.add_argument("-o", "--output", metavar="DIR",
                        help="write model.png, rtl.png and diff.png here (always on a mismatch; default out/cosim)")


def _probability(text: str) -> float:
    import argparse
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"stall probability must be a number, not {text!r}") from None
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"stall probability must be in [0, 1), not {text!r}")
    return value


def run(args) -> int:
    from gbump.model.files import output_folder
    from gbump.model.pipeline import workers
    from gbump.model.scene.description import load_scene
    from gbump.testbench.simulation.cosim import cosim_scene, make_engine
    from gbump.testbench.simulation.protocol import EngineError
    from gbump.testbench.simulation.stalls import StallPattern

    if args.output:
        output_folder(args.output)  # a bad folder fails before the work, not after it
    # The simulator runs beside the model's fragment stage: it keeps one core, the model the rest.
    workers.set_jobs(max((os.cpu_count() or 1) - 1, 1))
    cfg = config_from_args(args)
    scene = load_scene(args.scene)
    engine = make_engine(args.engine, cfg)
    stalls = StallPattern(args.seed, args.stall, args.stall)
    try:
        report = cosim_scene(scene, cfg, args.size, engine, stalls, skip=not args.no_skip)
    except EngineError as e:
        print(f"gbump cosim: RTL failure: {e}")
        return 1
    written = []
    if args.output or not report.equal:
        written = _write_images(Path(args.output or "out/cosim"), report)
    if args.json:
        doc = {"scene": args.scene, "size": list(args.size), "config": cfg.digest(),
               "stalls": {"seed": args.seed, "probability": args.stall}, **report.as_json(),
               "images": [str(p) for p in written]}
        print(json.dumps(doc, indent=2))
    else:
        _print_report(args, report, written)
    return 0 if report.equal else 1


def _print_report(args, report, written):
    w, h = args.size
    r = report.result
    per = r.cycles / report.fragments if report.fragments else 0.0
    verdict = "every pixel equal" if report.equal else f"{report.mismatch_count} pixels differ"
    print(f"cosim {args.scene} {w}x{h} on {report.engine}: {report.fragments} fragments, {verdict}")
    print(f"  {r.cycles} cycles ({per:.2f} per fragment, {report.light_cycles} fragment-light cycles), "
          f"model {report.seconds['render']:.2f} s, RTL {report.seconds['engine']:.2f} s"
          + (" (begun at start-up)" if r.head_start == "taken" else "")
          + (f", build {report.seconds['build']:.1f} s" if report.seconds["build"] else ""))
    if report.compare is not None:
        from gbump.model.metrics import json_ready
        for line in compare_lines("the model", json_ready(report.compare)):
            print(f"  RTL {line}")
    for m in report.mismatches:
        print(f"  pixel {tuple(m['pixel'])}: triangle {m['triangle']}, fragment {m['fragment']}, "
              f"inputs {m['inputs']}: expected {m['expected']}, got {m['got']}")
    for path in written:
        print(f"  wrote {path}")


def _write_images(out: Path, report) -> list[Path]:
    from gbump.model.files import output_folder
    from gbump.model.image_io import write_image

    output_folder(out)
    images = report.images
    color_max = images["color_max"]
    diff = np.abs(images["model"].astype(np.int64) - images["rtl"].astype(np.int64))
    # Any difference shows at least at a quarter of full scale; larger ones brighter.
    visible = np.where(diff > 0, np.minimum(0.25 + diff / color_max, 1.0), 0.0)
    paths = [out / "model.png", out / "rtl.png", out / "diff.png"]
    write_image(paths[0], images["model"], color_max)
    write_image(paths[1], images["rtl"], color_max)
    write_image(paths[2], visible)
    return paths
