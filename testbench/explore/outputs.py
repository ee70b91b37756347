"""The outputs of ``gbump explore``: ``points.csv``, ``front.json``, two plots and ``index.html``.

Each plot has a panel per storage class (palette index or direct normals):
every point, its two-objective front (gates against the worst-case bound,
or against the covered mean error), the paper's 10,000 to 25,000 GE as a
band, and the presets marked. Every file is written atomically.
"""

from __future__ import annotations

import html

from gbump.model.config import EngineConfig
from gbump.model.files import output_folder, save_figure, write_csv, write_json, write_text
from gbump.model.presets import PRESETS

from gbump.testbench.explore.front import OBJECTIVES, STORAGE_CLASSES, front_2d, non_dominated, storage_class
from gbump.testbench.gates.report import PAPER_RANGE

__all__ = ["PLOTS", "write_outputs"]

# File, y column, y label.
PLOTS = (
    ("front_bound.png", "bound_lsb", "worst-case bound against float, LSB"),
    ("front_error.png", "covered_mean_float", "covered mean error against float, LSB"),
)


def write_outputs(exploration, out_dir, meta: dict) -> dict:
    """Write the four outputs into ``out_dir``; return their paths by kind."""
    out = output_folder(out_dir)
    rows = exploration.rows
    default = EngineConfig().digest()
    on_front = non_dominated(rows)
    for row, keep in zip(rows, on_front):
        row["on_front"] = bool(keep)
        row["is_default"] = row["digest"] == default
    paths = {"csv": out / "points.csv", "json": out / "front.json", "html": out / "index.html"}
    write_csv(paths["csv"], rows, dict.fromkeys(key for row in rows for key in row))
    front = {"objectives": [name for name, _ in OBJECTIVES], "goals": dict(OBJECTIVES), **meta,
             "method": exploration.method, "points_evaluated": exploration.evaluated,
             "points_cached": exploration.cached, "seconds": round(exploration.seconds, 1),
             "points": [row for row in rows if row["on_front"]]}
    write_json(paths["json"], front, indent=1)
    for name, y, label in PLOTS:
        paths[name] = out / name
        _plot(paths[name], rows, y, label)
    write_text(paths["html"], _page(front, rows))
    return paths


def _plot(path, rows, y, label) -> None:
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fig, axes = plt.subplots(1, len(STORAGE_CLASSES), figsize=(11, 4.2), sharey=True, squeeze=False)
    for ax, cls in zip(axes[0], STORAGE_CLASSES):
        points = [r for r in rows if storage_class(r) == cls]
        ax.axvspan(*PAPER_RANGE, color="0.9", label="paper: 10k–25k GE")
        if points:
            ax.scatter([r["ge"] for r in points], [r[y] for r in points], s=14, color="0.55", label="points")
            front = front_2d(points, "ge", y)
            ax.step([r["ge"] for r in front], [r[y] for r in front], where="post", color="C0", label="front")
        for r in points:
            if r["name"] in PRESETS or r["name"] == "base":
                ax.scatter([r["ge"]], [r[y]], marker="*", s=140, color="C3", zorder=3)
                ax.annotate(r["name"], (r["ge"], r[y]), textcoords="offset points", xytext=(5, 5), fontsize=8)
        bits = sorted({r["storage_bits_per_texel"] for r in points})
        ax.set_title(f"{cls} normals ({', '.join(map(str, bits)) or 'no'} bits per texel)")
        ax.set_xlabel("NAND2 gate equivalents (flat, memories as RAM)")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel(label)
    axes[0][-1].legend(fontsize=7, loc="best")
    fig.tight_layout()
    save_figure(path, fig, dpi=110)
    plt.close(fig)


_COLUMNS = ("name", "ge", "ff", "ram_bits", "storage_bits_per_texel", "light_slots", "bound_1_s32", "bound_n_s32",
            "bound_lsb", "diffuse_lsb", "covered_psnr_float", "covered_mean_float", "covered_max_float", "covered_psnr_ideal",
            "covered_mean_ideal", "covered_max_ideal", "covered_pixels",
            "cycles_per_fragment", "normal_source", "normal_bits", "vector_bits", "light_bits", "color_bits", "digest")


def _cell(value):
    return f"{value:,.2f}" if isinstance(value, float) else html.escape(str(value))


def _page(front, rows) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in _COLUMNS)
    body = "".join("<tr>" + "".join(f"<td>{_cell(r.get(c, ''))}</td>" for c in _COLUMNS) + "</tr>"
                   for r in sorted(front["points"], key=lambda r: r["ge"]))
    lo, hi = PAPER_RANGE
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>gbump explore</title>
<style>body{{font-family:sans-serif;margin:2em}} table{{border-collapse:collapse;font-size:85%}}
td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}} img{{max-width:100%}}</style></head>
<body><h1>Gates against error: the front</h1>
<p>{len(rows)} points ({front['points_evaluated']} evaluated, {front['points_cached']} from the cache),
{html.escape(front['method'])}; scenes {html.escape(', '.join(front['scenes']))} at
{front['size'][0]}×{front['size'][1]}. The grey band is the paper's {lo:,} to {hi:,} GE; stars are presets.
Objectives: {html.escape(', '.join(f'{n} ({g})' for n, g in front['goals'].items()))}.
Every point is in <a href="points.csv">points.csv</a>, the front in <a href="front.json">front.json</a>.</p>
<h2>GE against the worst-case bound</h2><img src="front_bound.png" alt="GE against bound">
<h2>GE against the covered mean error</h2><img src="front_error.png" alt="GE against mean error">
<h2>The {len(front['points'])} non-dominated points</h2>
<table><tr>{head}</tr>{body}</table>
</body></html>
"""
