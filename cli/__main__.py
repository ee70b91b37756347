"""The ``gbump`` command line: one verb per module, errors as one line."""

from __future__ import annotations

import argparse
import importlib
import sys

from gbump.model.errors import GbumpError

# Each verb is a module of gbump.verbs with NAME, HELP, add_arguments(parser) and run(args).
VERBS = ["config", "gates", "verilog", "cosim", "render", "figures", "compare", "bench"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gbump",
        description="Gouraud bump-mapping engine: golden model, RTL generator and co-verification.")
    sub = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    for verb in VERBS:
        module = importlib.import_module(f"gbump.verbs.{verb.replace('-', '_')}")
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except GbumpError as e:
        print(f"gbump {args.verb}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"gbump {args.verb}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
