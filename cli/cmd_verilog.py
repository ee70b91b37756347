"""``gbump verilog``: write the fragment pipeline's Verilog and its port description."""

from __future__ import annotations

import sys

from gbump.model.errors import ConfigError, GbumpError

from .common import add_config_option, config_from_args

NAME = "verilog"
HELP = "write the RTL fragment pipeline as Verilog (gbump_fragment_pipeline.v) with ports.json"


def add_arguments(parser):
    add_config_option(parser)
    parser.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory (created if missing)")
    parser.add_argument("--lint", action="store_true",
                        help="also run Verilator's lint (-Wall, documented waivers) on the output")
    parser.add_argument("--synth", action="store_true",
                        help="also synthesize the output with Yosys and check it has no latches")


def run(args) -> int:
    # Imported here so that the other verbs never pay for loading Amaranth.
    from gbump.hdl.verilog import generate_verilog

    cfg = config_from_args(args)
    try:
        paths = generate_verilog(cfg, args.out)
    except ConfigError as e:
        where = args.config or "the built-in configuration"
        raise ConfigError(f"{where}: {e}") from None
    except OSError as e:
        raise GbumpError(f"{args.out}: cannot write the Verilog: {e.strerror}") from None
    for path in paths:
        print(path)
    return _checks(args, paths[0])


def _checks(args, verilog_path) -> int:
    from gbump.hdl.verilog_checks import run_lint, run_synth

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
