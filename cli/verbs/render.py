"""``gbump render``: render a scene in one of the three modes, write it, compare modes."""

from __future__ import annotations

import time
import warnings

from gbump.model.engines import ENGINE_NAMES, GOURAUD, render_engine
from gbump.model.errors import AccuracyWarning, GbumpError

from gbump.model.progress import task

from gbump.common import add_config_option, add_jobs_option, apply_jobs, compare_lines, config_from_args, parse_size

NAME = "render"
HELP = "render a scene (built-in name or TOML file) with the fixed engine, its float twin or the ideal reference"

MODES = ("fixed", "float", "ideal")


def add_arguments(parser):
    parser.add_argument("scene", metavar="SCENE", help="a built-in scene name or a scene file (TOML)")
    parser.add_argument("--mode", choices=MODES, default="fixed", help="rendering (default: fixed)")
    parser.add_argument("--engine", choices=ENGINE_NAMES, default=GOURAUD,
                        help="bump engine: gouraud (this one, in --mode; the default) or a surveyed one, "
                             "a float model (docs/engines.md)")
    parser.add_argument("--size", type=parse_size, default=(640, 480), metavar="WxH", help="frame size (default 640x480)")
    add_config_option(parser)
    parser.add_argument("-o", "--out", metavar="OUT", help="write the image (any format OpenImageIO writes: .png, .exr, .tif)")
    parser.add_argument("--compare", choices=MODES, metavar="MODE", help="also render MODE and report the error metrics")
    parser.add_argument("--error-image", metavar="FILE", help="with --compare: write |a - b| x 8 as an image")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object with counts, seconds, metrics and what was skipped")
    parser.add_argument("--no-skip", action="store_true",
                        help="turn off the lossless skips (per-triangle light culling, the fragment stage's shortcuts)")
    add_jobs_option(parser)


def run(args) -> int:
    from gbump.model.spec.frame_bounds import frame_error_bound, shininess_warning
    from gbump.model.image_io import check_image_output, load_meanwhile, write_image
    from gbump.model.metrics import compare_images, error_image, json_ready
    from gbump.model.pipeline.prepare import prepare_scene
    from gbump.model.pipeline.render import build_frame, render_frame
    from gbump.model.pipeline.visible import render_visible
    from gbump.model.scene.description import load_scene

    if args.error_image and not args.compare:
        raise GbumpError("--error-image needs --compare MODE")
    for path in (args.out, args.error_image):
        if path:
            check_image_output(path)  # before the render, so a bad path costs nothing
    cfg = config_from_args(args)
    apply_jobs(args)
    scene = load_scene(args.scene)
    if (warning := shininess_warning(cfg, scene)) is not None:
        warnings.warn(warning, AccuracyWarning, stacklevel=1)
    start = time.perf_counter()
    prepared = prepare_scene(scene, cfg)
    assets = time.perf_counter() - start
    if args.out or args.error_image:
        load_meanwhile()   # the image library loads while the frame renders
    # The fixed frame alone is shaded where it shows; a comparison or another engine needs every fragment.
    visible = args.engine == GOURAUD and args.mode == "fixed" and not args.compare
    with task(f"render {scene.name}") as bar:
        if visible:
            result = render_visible(prepared, args.size, skip=not args.no_skip, progress=bar.update, keep=False)
        else:
            frame = build_frame(prepared, size=args.size, progress=bar.update)
    if not visible:
        result = (render_frame(frame, args.mode, skip=not args.no_skip) if args.engine == GOURAUD
                  else render_engine(frame, args.engine))
    report = {
        "scene": scene.name, "engine": args.engine, "mode": result.mode, "size": list(args.size),
        "fragments": result.stats["fragments"], "shaded": result.stats.get("shaded", result.stats["fragments"]),
        "triangles": {
            **{key: result.stats[key] for key in ("triangles", "drawn", "culled", "clipped_out", "degenerate_uv")},
            "skipped": result.stats["zero_area"] + result.stats["zero_area_window"],
        },
        "seconds": {"assets": round(assets, 6), **{key: round(value, 6) for key, value in result.timings.items()}},
    }
    if "skip" in result.stats:
        report["skip"] = result.stats["skip"]
    if args.out:
        write_image(args.out, result.image, result.color_max if result.mode == "fixed" else None)
        report["out"] = args.out
    if args.compare:
        other = render_frame(frame, args.compare)
        a_max = result.color_max if result.mode == "fixed" else None
        b_max = other.color_max if args.compare == "fixed" else None
        metrics = json_ready(compare_images(result.image, other.image, a_max, b_max, result.covered()))
        report["compare"] = {"mode": args.compare, **metrics}
        if {result.mode, args.compare} == {"fixed", "float"}:
            bound = frame_error_bound(cfg, scene, result.stats["dda_max_steps"])
            report["compare"]["bound_lsb"] = bound * 255 / cfg.color_max
        if args.error_image:
            write_image(args.error_image, error_image(result.image, other.image, a_max, b_max))
    if args.json:
        import json   # here: only --json needs it, and a plain render starts up without it

        print(json.dumps(report, indent=2))
    else:
        _print(report)
    return 0


def _print(report):
    t = report["triangles"]
    print(f"{report['scene']}: {report['mode']} {report['size'][0]}x{report['size'][1]}, "
          f"{report['fragments']} fragments ({report['shaded']} shaded), {t['drawn']} of {t['triangles']} triangles drawn "
          f"({t['culled']} culled, {t['clipped_out']} clipped, {t['skipped']} zero-area skipped), "
          f"{report['seconds']['frame']:.3f} s")
    if "compare" in report:
        c = report["compare"]
        bound = f", bound {c['bound_lsb']:.2f}" if "bound_lsb" in c else ""
        print("\n".join(compare_lines(c["mode"], c, bound)))
    if "out" in report:
        print(f"wrote {report['out']}")
