"""``gbump config``: show, check and write engine configurations."""

from __future__ import annotations

import json

from gbump.model.files import output_file
from gbump.model.spec.bounds import fragment_error_bound

from gbump.common import add_config_option, config_from_args

NAME = "config"
HELP = "show the engine configuration (default or --config FILE) and its error bounds"


def add_arguments(parser):
    add_config_option(parser)
    parser.add_argument("--show", action="store_true", help="print the configuration as TOML (the default action)")
    parser.add_argument("--write", metavar="FILE", help="write the configuration to FILE as TOML")
    parser.add_argument("--bounds", action="store_true", help="print the worst-case error bounds per stage")
    parser.add_argument("--shininess", type=float, default=32.0, help="shininess for --bounds (default 32)")
    parser.add_argument("--json", action="store_true", help="print the configuration (and bounds) as JSON")


def run(args) -> int:
    if args.write:
        output_file(args.write)
    cfg = config_from_args(args)
    if args.write:
        cfg.save(args.write)
    bounds = fragment_error_bound(cfg, args.shininess) if args.bounds else None
    if args.json:
        doc = {"config": {name: getattr(cfg, name) for name in cfg.field_docs()}, "digest": cfg.digest()}
        if bounds:
            doc["bounds"] = {"shininess": args.shininess, **bounds.as_dict()}
        print(json.dumps(doc, indent=2))
        return 0
    if args.show or not (args.write or args.bounds):
        print(cfg.to_toml(), end="")
    if bounds:
        print(f"# worst-case error against float, shininess {args.shininess:g}, {cfg.n_lights} lights")
        for name, value in bounds.as_dict().items():
            print(f"{name:>14} = {value:.6g}")
    return 0
