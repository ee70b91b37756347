"""``gbump vectors``: test vectors and a self-checking Verilog testbench of a scene, for any simulator."""

from __future__ import annotations

from gbump.common import add_config_option, config_from_args, parse_stream_size
from gbump.verbs.cosim import _probability

NAME = "vectors"
HELP = ("export a scene's fragment stream as $readmemh vectors with a self-checking Verilog-2005 "
        "testbench (tb.v), the Verilog and run scripts for Icarus and Verilator")


def add_arguments(parser):
    parser.add_argument("scene", metavar="SCENE", help="a built-in scene name or a scene file (TOML)")
    add_config_option(parser)
    parser.add_argument("--size", type=parse_stream_size, default=(64, 64), metavar="WxH",
                        help="frame size (default 64x64)")
    parser.add_argument("--stall", type=_probability, default=0.1, metavar="P",
                        help="probability per cycle that tb.v withholds frag.valid and color.ready "
                             "(default 0.1; 0 for none)")
    parser.add_argument("--seed", type=_seed, default=1, metavar="N", help="seed of tb.v's stall pattern (default 1)")
    parser.add_argument("--no-skip", action="store_true",
                        help="send the unculled stream (per-triangle light culling off)")
    parser.add_argument("-o", "--out", required=True, metavar="DIR", help="output folder (created if missing)")


def _seed(text: str) -> int:
    import argparse
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed must be a whole number, not {text!r}") from None
    if not 0 <= value < 1 << 56:
        raise argparse.ArgumentTypeError(f"seed must be between 0 and 2**56 - 1, not {text!r}")
    return value


def run(args) -> int:
    from gbump.model.files import output_folder
    from gbump.model.pipeline.render import render_scene
    from gbump.model.scene.description import load_scene
    from gbump.testbench.export.vectors import export_vectors
    from gbump.testbench.simulation.stalls import StallPattern

    output_folder(args.out)  # a bad folder fails before the work, not after it
    cfg = config_from_args(args)
    scene = load_scene(args.scene)
    w, h = args.size
    render = render_scene(scene, cfg, "fixed", args.size, skip=not args.no_skip)
    stalls = StallPattern(args.seed, args.stall, args.stall)
    source = f"scene {args.scene} at {w}x{h}, configuration {cfg.digest()}, stalls {args.stall} seed {args.seed}"
    paths = export_vectors(render.stream, args.out, stalls, source)
    for path in paths:
        print(path)
    stream = render.stream
    print(f"vectors {args.scene} {w}x{h}: {len(stream.fragments)} fragments of {len(set(stream.fragments['triangle']))} "
          f"triangles; run {args.out}/run_icarus.sh or {args.out}/run_verilator.sh")
    return 0
