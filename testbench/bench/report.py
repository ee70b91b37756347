"""The outputs of ``gbump bench``: CSV rows, per-configuration summaries, Pareto fronts, plots.

A configuration's summary pools its scenes: PSNR from the mean squared error
over every pixel of every scene, the largest maximum error, the mean of the
mean errors, and times and cycles per frame, averaged over the scenes. A configuration is on a Pareto front
when no other one is at least as good in both quantities and better in one;
the fronts are drawn against gate equivalents and against model time, for the
error against ``float`` (quantization) and against ``ideal`` (algorithm).
"""

from __future__ import annotations

import math

from gbump.model import files

__all__ = ["summarize", "pareto_front", "FRONTS", "write_csv", "markdown", "plot_fronts", "pooled_psnr"]

# (name, cost key, error key): the fronts the report names and plots.
FRONTS = (
    ("float error vs gates", "ge", "mean_float"),
    ("ideal error vs gates", "ge", "mean_ideal"),
    ("float error vs model time", "model_ms", "mean_float"),
    ("ideal error vs model time", "model_ms", "mean_ideal"),
)


def pooled_psnr(values) -> float:
    """PSNR of the pooled mean squared error of images of equal size, from their PSNRs."""
    mse = [0.0 if math.isinf(p) else 10 ** (-p / 10) for p in values]
    mean = sum(mse) / len(mse)
    return math.inf if mean == 0 else -10 * math.log10(mean)


def summarize(rows) -> list[dict]:
    """One summary per configuration, in first-seen order."""
    order, groups = [], {}
    for row in rows:
        if row["point"] not in groups:
            order.append(row["point"])
            groups[row["point"]] = []
        groups[row["point"]].append(row)
    out = []
    for name in order:
        g = groups[name]
        first = g[0]
        summary = {"point": name, "scenes": len(g)}
        for key in ("normal_source", "bump_filter", "normal_bits", "vector_bits", "light_bits", "color_bits",
                    "power_addr_bits", "power_data_bits"):
            summary[key] = first[key]
        for kind in ("float", "ideal"):
            summary[f"psnr_{kind}"] = pooled_psnr([r[f"psnr_{kind}"] for r in g])
            summary[f"max_{kind}"] = max(r[f"max_{kind}"] for r in g)
            summary[f"mean_{kind}"] = sum(r[f"mean_{kind}"] for r in g) / len(g)
        summary["within_bound"] = all(r["max_float"] <= r["bound_float"] for r in g)
        for key in ("model_ms", "model_ms_no_skip", "fragment_ms", "fragment_ms_no_skip", "light_cycles",
                    "light_cycles_no_skip", "rtl_cycles", "rtl_cycles_no_skip", "frame_us", "cosim_s"):
            if key in first:
                summary[key] = sum(r[key] for r in g) / len(g)
        summary["equal"] = all(r["model_equal"] and r.get("rtl_equal", True) for r in g)
        for key in ("ge", "ram_bits"):
            if key in first:
                summary[key] = first[key]
        out.append(summary)
    return out


def pareto_front(items, cost: str, error: str) -> list:
    """The items no other item beats in both ``cost`` and ``error`` (lower is better), by cost."""
    usable = [s for s in items if cost in s and error in s]
    front = [s for s in usable
             if not any(o[cost] <= s[cost] and o[error] <= s[error] and (o[cost] < s[cost] or o[error] < s[error])
                        for o in usable)]
    return sorted(front, key=lambda s: (s[cost], s[error]))


def write_csv(path, rows) -> None:
    keys = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    files.write_csv(path, rows, keys)


def _num(value, digits=2):
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:,.{digits}f}"
    if isinstance(value, int):
        return f"{value:,}"
    return str(value)


def _count(n, noun):
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _table(head, lines):
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(cells) + " |" for cells in lines]
    return "\n".join(out) + "\n"


def markdown(meta: dict, summaries, rows, fronts, skip_rows, fast_paths, peer) -> str:
    """The benchmark's report (``bench.md``)."""
    clock = meta["clock_mhz"]
    parts = [f"# `gbump bench` ({meta['sweep']})\n\n",
             f"`{meta['command']}`: {_count(len(summaries), 'configuration')} × {_count(len(meta['scenes']), 'scene')} "
             f"({', '.join(meta['scenes'])}) at {meta['size'][0]}×{meta['size'][1]}, "
             f"{meta['repeat']} timed run(s) each; RTL on Verilator; frame time at a nominal {clock:g} MHz clock; "
             f"total {meta['seconds']:.0f} s.\n\n",
             "Errors in 8-bit LSBs against `float` (quantization) and `ideal` (the algorithm), pooled over the "
             "scenes; times and cycles per frame, the mean over the scenes, skipping on.\n\n"]
    head = ["configuration", "normals", "filter", "nb", "vb", "lb", "cb", "table", "entry",
            "PSNR float", "max float", "mean float", "PSNR ideal", "mean ideal",
            "model ms", "RTL cycles", f"µs @ {clock:g} MHz", "cosim s", "GE", "bit-exact, in bound"]
    lines = []
    for s in summaries:
        lines.append([s["point"], s["normal_source"], s["bump_filter"], str(s["normal_bits"]),
                      str(s["vector_bits"]), str(s["light_bits"]), str(s["color_bits"]), str(1 << s["power_addr_bits"]),
                      str(s["power_data_bits"]), _num(s["psnr_float"]), _num(s["max_float"]),
                      _num(s["mean_float"], 3), _num(s["psnr_ideal"]), _num(s["mean_ideal"], 3),
                      _num(s["model_ms"], 1), _num(s.get("rtl_cycles", "—"), 0), _num(s.get("frame_us", "—"), 1),
                      _num(s.get("cosim_s", "—"), 3), _num(s.get("ge", "—"), 0),
                      _num(s["equal"] and s["within_bound"])])
    parts.append(_table(head, lines))
    parts.append("\n## Pareto fronts\n\n")
    for name, members in fronts.items():
        parts.append(f"- {name}: " + (", ".join(f"`{m}`" for m in members) or "(no data)") + "\n")
    if skip_rows:
        parts.append("\n## What skipping saves\n\n" + skip_table(skip_rows))
    if fast_paths:
        parts.append("\n## The fragment stage's shortcuts\n\n" + fast_path_table(fast_paths))
    if peer:
        parts.append("\n## Peer: Mesa llvmpipe\n\n" + peer_text(peer) + "\n")
    return "".join(parts)


def skip_table(rows) -> str:
    head = ["configuration", "scene", "light slots culled", "fragment-light cycles off → on",
            "RTL cycles off → on", "saved", "unperturbed fragments", "model ms off → on",
            "fragment stage ms off → on", "cosim s off → on"]
    lines = []
    for r in rows:
        saved = r.get("rtl_cycles_no_skip", 0) - r.get("rtl_cycles", 0)
        base = r.get("rtl_cycles_no_skip") or 1
        lines.append([r["point"], r["scene"], _num(r["slots_disabled"]),
                      f"{r['light_cycles_no_skip']:,} → {r['light_cycles']:,}",
                      f"{r.get('rtl_cycles_no_skip', 0):,} → {r.get('rtl_cycles', 0):,}",
                      f"{saved / base:.1%}", _num(r["unperturbed_fragments"]),
                      f"{r['model_ms_no_skip']:.1f} → {r['model_ms']:.1f}",
                      f"{r['fragment_ms_no_skip']:.1f} → {r['fragment_ms']:.1f}",
                      f"{r.get('cosim_s_no_skip', 0):.3f} → {r.get('cosim_s', 0):.3f}"])
    return _table(head, lines)


def fast_path_table(fast_paths) -> str:
    head = ["scene", "specification ms", "specification, lights culled", "fast stage ms",
            *[f"without {p}" for p in ("enabled_only", "black_colour")],
            "fragment-light ops", "left out: disabled", "black"]
    lines = []
    for name, f in fast_paths.items():
        t, w = f["ms"], f["work"]
        lines.append([name, f"{t['specification']:.2f}", f"{t['specification_culled']:.2f}", f"{t['fast']:.2f}",
                      f"{t['without_enabled_only']:.2f}",
                      f"{t['without_black_colour']:.2f}", _num(w["specification"]), _num(w["enabled_only"]),
                      _num(w["black_colour"])])
    return _table(head, lines)


def peer_text(peer) -> str:
    if "skipped" in peer:
        return f"Peer not run: {peer['skipped']}"
    m = peer["model"]
    return (f"`bench-torus` at {peer['size']}×{peer['size']} ({m['fragments']:,} fragments, 4 bump lights): "
            f"model {m['frame_ms']:.1f} ms per frame with skipping ({m['frame_ms_no_skip']:.1f} ms without), "
            f"llvmpipe {peer['peer_ms']:.1f} ms (runs {', '.join(f'{t:.1f}' for t in peer['runs_ms'])}): "
            f"ratio model / llvmpipe **{peer['ratio']:.2f}×** ({peer['ratio_no_skip']:.2f}× without skipping), "
            f"measured in the same run.")


def plot_fronts(path, summaries, cost: str, cost_label: str) -> None:
    """Error against ``cost`` for every configuration, float and ideal, fronts joined, names on them."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for ax, (error, label) in zip(axes, (("mean_float", "against float (quantization)"),
                                         ("mean_ideal", "against ideal (algorithm)"))):
        usable = [s for s in summaries if cost in s]
        ax.scatter([s[cost] for s in usable], [s[error] for s in usable], color="0.6", s=18)
        front = pareto_front(usable, cost, error)
        ax.plot([s[cost] for s in front], [s[error] for s in front], "o-", color="tab:red", label="Pareto front")
        for j, s in enumerate(front):
            # Alternate above and below: neighbours on a front are often close.
            ax.annotate(s["point"], (s[cost], s[error]), textcoords="offset points",
                        xytext=(4, 6 if j % 2 == 0 else -12), fontsize=8)
        ax.set_xlabel(cost_label)
        if cost == "ge":
            ax.axvline(25_000, color="tab:green", linestyle="--", linewidth=1,
                       label="the paper's upper figure, 25,000 GE")
        ax.legend(loc="lower left", fontsize=8)
        ax.set_ylabel("mean absolute error, 8-bit LSB")
        ax.set_title(f"error {label}")
        if all(s[error] > 0 for s in usable):
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    files.save_figure(path, fig, dpi=110)
    plt.close(fig)
