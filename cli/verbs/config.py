"""``gbump config``: show, check and write engine configurations."""

from __future__ import annotations

import json

from gbump.model.errors import ConfigError
from gbump.model.files import output_file
from gbump.model.spec.bound_cache import stage_bounds

from gbump.common import add_config_option, config_from_args, positive_int

NAME = "config"
HELP = "show the engine configuration (default or --config FILE) and its error bounds"


def add_arguments(parser):
    add_config_option(parser)
    parser.add_argument("--show", action="store_true", help="print the configuration as TOML (the default action)")
    parser.add_argument("--write", metavar="FILE", help="write the configuration to FILE as TOML")
    parser.add_argument("--bounds", action="store_true", help="print the worst-case error bounds per stage")
    parser.add_argument("--shininess", type=float, default=32.0, help="shininess for --bounds (default 32)")
    parser.add_argument("--lights", type=positive_int, metavar="N",
                        help="lit lights for --bounds (default: every light slot)")
    parser.add_argument("--json", action="store_true", help="print the configuration (and bounds) as JSON")


def run(args) -> int:
    if args.write:
        output_file(args.write)
    cfg = config_from_args(args)
    if args.write:
        cfg.save(args.write)
    lights = cfg.n_lights if args.lights is None else args.lights
    if lights > cfg.n_lights:
        raise ConfigError(f"--lights {lights}: the engine has {cfg.n_lights} light slots (n_lights)")
    bounds = stage_bounds(cfg, args.shininess, lights=lights) if args.bounds else None
    if args.json:
        doc = {"config": {name: getattr(cfg, name) for name in cfg.field_docs()}, "digest": cfg.digest()}
        if bounds:
            doc["bounds"] = {"shininess": args.shininess, "lights": lights, **bounds.as_dict()}
        print(json.dumps(doc, indent=2))
        return 0
    if args.show or not (args.write or args.bounds):
        print(cfg.to_toml(), end="")
    if bounds:
        print(f"# worst-case error against float, shininess {args.shininess:g}, {lights} of {cfg.n_lights} lights lit")
        for name, value in bounds.as_dict().items():
            print(f"{name:>14} = {value:.6g}")
    return 0
