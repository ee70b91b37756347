"""``gbump verilog``: write the fragment pipeline's Verilog and its port description."""

from __future__ import annotations

import sys
from pathlib import Path

from gbump.model.errors import ConfigError, GbumpError
from gbump.model.files import output_folder

from gbump.common import add_config_option, config_from_args, parse_size

NAME = "verilog"
HELP = "write the RTL fragment pipeline as Verilog (gbump_fragment_pipeline.v) with ports.json"


def add_arguments(parser):
    add_config_option(parser)
    parser.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory (created if missing)")
    parser.add_argument("--lint", action="store_true",
                        help="also run Verilator's lint (-Wall, documented waivers) on the output")
    parser.add_argument("--synth", action="store_true",
                        help="also synthesize the output with Yosys and check it has no latches")
    parser.add_argument("--for-scene", metavar="SCENE",
                        help="elaborate only what SCENE needs (light slots, units, palette entries), "
                             "write its configuration to DIR/engine.toml and report its gate count")
    parser.add_argument("--size", type=parse_size, default=(320, 240), metavar="WxH",
                        help="with --for-scene: the frame whose stream decides what is needed (default 320x240)")
    parser.add_argument("--no-gates", action="store_true", help="with --for-scene: skip the gate count")


def run(args) -> int:
    # Imported here so that the other verbs never pay for loading Amaranth.
    from gbump.hdl.verilog import generate_verilog

    output_folder(args.out)  # a bad folder fails before the work, not after it
    cfg = config_from_args(args)
    hardware = _for_scene(args, cfg) if args.for_scene else None
    if hardware is not None:
        cfg = hardware.reduced
    try:
        paths = generate_verilog(cfg, args.out)
        if hardware is not None:
            paths.append(Path(args.out) / "engine.toml")
            cfg.save(paths[-1])
    except ConfigError as e:
        where = args.config or (f"preset {args.preset!r}" if args.preset else "the built-in configuration")
        raise ConfigError(f"{where}: {e}") from None
    except OSError as e:
        raise GbumpError(f"{args.out}: cannot write the Verilog: {e.strerror}") from None
    for path in paths:
        print(path)
    if hardware is not None and not args.no_gates:
        _print_gates(hardware)
    return _checks(args, paths[0])


def _for_scene(args, cfg):
    from gbump.model.scene.description import load_scene
    from gbump.testbench.gates.scene_hardware import scene_hardware

    hardware = scene_hardware(load_scene(args.for_scene), cfg, args.size)
    changes = hardware.changes()
    w, h = hardware.size
    what = ", ".join(f"{name} {a} -> {b}" for name, (a, b) in changes.items()) or "nothing to drop"
    print(f"{args.for_scene} at {w}x{h} needs: {what}")
    return hardware


def _print_gates(hardware):
    from gbump.testbench.gates.estimate import SynthesisError
    from gbump.testbench.gates.scene_hardware import gate_comparison

    try:
        gates = gate_comparison(hardware)
    except SynthesisError as e:
        raise GbumpError(f"synthesis failed: {e}") from None
    r, f = gates["reduced"], gates["full"]
    print(f"gates: {r['ge']:,.0f} GE and {r['ram_bits']:,} RAM bits for the scene, "
          f"{f['ge']:,.0f} GE and {f['ram_bits']:,} RAM bits for the full engine ({gates['ratio']:.0%})")


def _checks(args, verilog_path) -> int:
    from gbump.testbench.gates.verilog_checks import run_lint, run_synth

    status = 0
    if args.lint:
        result = run_lint(verilog_path)
        print(f"lint: {'clean' if result.ok else 'FAILED'}")
        if not result.ok:
            print(result.output, file=sys.stderr)
            status = 1
    if args.synth:
        result = run_synth(verilog_path)
        if result.ok:
            flops = sum(n for name, n in result.cells.items() if "DFF" in name)
            print(f"synth: clean, {result.cells.get('total', 0)} cells, {flops} flip-flops, no latches")
        else:
            print("synth: FAILED", file=sys.stderr)
            print(result.output, file=sys.stderr)
            status = 1
    return status
