"""The figure gallery: each panel's PNGs and one ``index.html`` that shows them side by side.

Per panel three images — the fixed engine's, the ``ideal`` reference and
the error ``|engine − ideal| × 8`` — and under them the metrics; beside
them ``figures.json`` with every number, for scripts.
"""

from __future__ import annotations

import html
import math
from pathlib import Path

from gbump.model.files import output_folder, write_json, write_text
from gbump.model.image_io import write_image

__all__ = ["write_gallery", "panel_files"]

_STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 90em; }
h2 { margin-top: 2em; }
.panel { margin: 1em 0 2em; }
.row { display: flex; gap: 1em; flex-wrap: wrap; }
figure { margin: 0; }
figcaption { font-size: 90%; color: #444; }
img { image-rendering: pixelated; border: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 90%; margin-top: 0.5em; }
td { padding: 0.1em 0.8em 0.1em 0; }
"""


def panel_files(key: str) -> dict:
    """The file names of one panel's images."""
    return {"engine": f"fig{key}.png", "ideal": f"fig{key}-ideal.png", "error": f"fig{key}-error.png"}


def _number(value, digits=2):
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def _metric_rows(m: dict) -> list:
    rows = [
        ("PSNR against ideal, covered pixels", f"{_number(m['covered']['psnr_db'])} dB"),
        ("mean / max error, covered pixels",
         f"{_number(m['covered']['mean_abs_lsb'], 3)} / {_number(m['covered']['max_abs_lsb'])} LSB"),
        ("PSNR / mean error, whole frame", f"{_number(m['psnr_db'])} dB / {_number(m['mean_abs_lsb'], 3)} LSB"),
        ("differing pixels", f"{m['differing_pixels']} of {m['pixels']}"),
        ("flat-shaded triangles", f"{100 * m['flat_triangles']:.1f} % of those the reference shades"),
        ("light-loop cycles", f"{m['light_cycles']:,}"),
    ]
    if m["black_texel_fragments"]:
        rows.append(("mean colour on black texels", f"{_number(m['black_texel_lsb'])} LSB "
                                                    f"({m['black_texel_fragments']} fragments)"))
    return rows


def _panel_html(result) -> str:
    p, files = result.panel, panel_files(result.panel.key)
    width, height = result.engine.size
    images = "".join(
        f'<figure><img src="{files[k]}" width="{width}" height="{height}" alt="{html.escape(label)}">'
        f"<figcaption>{html.escape(label)}</figcaption></figure>"
        for k, label in (("engine", "fixed-point engine"), ("ideal", "ideal reference"), ("error", "error × 8")))
    rows = "".join(f"<tr><td>{html.escape(a)}</td><td>{html.escape(b)}</td></tr>" for a, b in _metric_rows(result.metrics))
    return (f'<div class="panel" id="fig{p.key}"><h3>{html.escape(p.title)}</h3>'
            f'<div class="row">{images}</div><table>{rows}</table></div>')


def write_gallery(out_dir, rendered, cfg, size) -> Path:
    """Write every panel of ``rendered`` (a list of (Figure, [PanelResult])) and the index into ``out_dir``.

    Returns the path of ``index.html``.
    """
    out = output_folder(out_dir)
    sections, numbers = [], {}
    for figure, results in rendered:
        for r in results:
            files = panel_files(r.panel.key)
            write_image(out / files["engine"], r.engine.image, r.engine.color_max)
            write_image(out / files["ideal"], r.reference.image)
            write_image(out / files["error"], r.error)
            numbers[r.panel.key] = {"figure": figure.number, "title": r.panel.title, "files": files,
                                    **{k: (None if isinstance(v, float) and math.isinf(v) else v)
                                       for k, v in r.metrics.items()}}
        body = "".join(_panel_html(r) for r in results)
        sections.append(f'<h2 id="figure{figure.number}">Figure {figure.number}: {html.escape(figure.caption)}</h2>'
                        f"<p>{html.escape(figure.shows)}</p>{body}")
    width, height = size
    index = out / "index.html"
    write_text(index,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        f"<title>Gouraud bump mapping: the paper's figures</title><style>{_STYLE}</style></head><body>"
        "<h1>Gouraud bump mapping: the paper's figures</h1>"
        f"<p>Rendered by the fixed-point engine at {width} × {height} (configuration {cfg.digest()}), each next "
        "to its ideal reference (per-pixel Phong with Blinn bump mapping) and the error image "
        "(|engine − ideal| × 8). Errors are in 8-bit LSBs.</p>"
        + "".join(sections) + "</body></html>\n")
    write_json(out / "figures.json", {"size": [width, height], "config": cfg.digest(), "panels": numbers})
    return index
