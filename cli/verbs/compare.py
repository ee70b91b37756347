"""``gbump compare``: one scene through the Gouraud bump engine and every surveyed engine."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from gbump.model.engines import ENGINES
from gbump.model.errors import GbumpError

from gbump.common import add_config_option, config_from_args, parse_size

NAME = "compare"
HELP = ("render a scene with the Gouraud bump engine and the surveyed engines (section 3): error against "
        "ideal and the arithmetic each needs per fragment")


def _engines(text):
    names = [n for n in text.split(",") if n]
    unknown = [n for n in names if n not in ENGINES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"--engines takes names from {', '.join(ENGINES)}, not {text!r}")
    return names


def add_arguments(parser):
    parser.add_argument("scene", metavar="SCENE", help="a built-in scene name or a scene file (TOML)")
    parser.add_argument("--size", type=parse_size, default=(320, 240), metavar="WxH", help="frame size (default 320x240)")
    parser.add_argument("--engines", type=_engines, metavar="A,B", help="surveyed engines to run (default: all)")
    add_config_option(parser)
    parser.add_argument("-o", "--out", metavar="DIR",
                        help="write compare.md, compare.json and each engine's image and error image here")
    parser.add_argument("--json", action="store_true", help="print the comparison as JSON")


def run(args) -> int:
    from gbump.model.engines.compare import compare_engines, format_table
    from gbump.model.files import output_folder, write_json, write_text
    from gbump.model.image_io import write_image
    from gbump.model.metrics import error_image
    from gbump.model.pipeline.prepare import prepare_scene
    from gbump.model.scene.description import load_scene

    if args.out:
        output_folder(args.out)  # a bad folder fails before the work, not after it
    cfg = config_from_args(args)
    prepared = prepare_scene(load_scene(args.scene), cfg)
    comparison = compare_engines(prepared, args.size, args.engines)
    table = format_table(comparison)
    if args.out:
        out = output_folder(args.out)
        write_text(out / "compare.md", table)
        write_json(out / "compare.json", comparison.as_dict())
        write_image(out / "ideal.png", comparison.ideal.image)
        for row in comparison.rows:
            stem = row.name.replace(" (", "-").replace(")", "")
            a_max = row.result.color_max if row.result.mode == "fixed" else None
            write_image(out / f"{stem}.png", row.result.image, a_max)
            write_image(out / f"{stem}-error.png", error_image(row.result.image, comparison.ideal.image, a_max, None))
    if args.json:
        print(json.dumps(comparison.as_dict(), indent=2))
    else:
        print(table, end="")
        if args.out:
            print(f"\nwrote {Path(args.out) / 'compare.md'}, compare.json and the images")
    return 0
