"""``gbump verilog``: write the fragment pipeline's Verilog and its port description."""

from __future__ import annotations

from gbump.model.errors import ConfigError, GbumpError

from .common import add_config_option, config_from_args

NAME = "verilog"
HELP = "write the RTL fragment pipeline as Verilog (gbump_fragment_pipeline.v) with ports.json"


def add_arguments(parser):
    add_config_option(parser)
    parser.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory (created if missing)")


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
    return 0
