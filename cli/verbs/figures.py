"""``gbump figures``: the paper's Figures 2 to 9 with their ideal references, as a gallery."""

from __future__ import annotations

import argparse

from gbump.model.progress import task

from gbump.common import add_config_option, config_from_args, parse_size

NAME = "figures"
HELP = "render the paper's Figures 2 to 9 with the fixed engine beside their ideal references (PNGs and index.html)"


def _numbers(text):
    try:
        return [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--only takes figure numbers like 2,7,8, not {text!r}") from None


def add_arguments(parser):
    parser.add_argument("-o", "--out", metavar="DIR", default="out/figures", help="gallery folder (default out/figures)")
    parser.add_argument("--size", type=parse_size, default=(400, 300), metavar="WxH", help="frame size (default 400x300)")
    parser.add_argument("--only", type=_numbers, metavar="N,N", help="just these figures (2 to 9)")
    add_config_option(parser)


def run(args) -> int:
    from gbump.model.gallery.figures import render_panel, select_figures
    from gbump.model.files import output_folder
    from gbump.model.gallery.page import write_gallery

    output_folder(args.out)  # a bad folder fails before the work, not after it
    cfg = config_from_args(args)
    figures = select_figures(args.only)
    rendered = []
    with task("figures", sum(len(f.panels) for f in figures)) as bar:
        for figure in figures:
            results = []
            for panel in figure.panels:
                results.append(render_panel(panel, cfg, args.size))
                bar.advance()
            rendered.append((figure, results))
    index = write_gallery(args.out, rendered, cfg, args.size)
    for figure, results in rendered:
        for r in results:
            m, c = r.metrics, r.metrics["covered"]
            print(f"Figure {r.panel.key:<10} covered pixels: PSNR {c['psnr_db']:6.2f} dB, mean {c['mean_abs_lsb']:.3f} "
                  f"LSB, max {c['max_abs_lsb']:6.2f} LSB; whole frame: PSNR {m['psnr_db']:6.2f} dB, mean "
                  f"{m['mean_abs_lsb']:.3f} LSB; against ideal  ({r.panel.title})")
    print(f"gallery: {index}")
    return 0
