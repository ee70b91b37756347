"""The outputs of a gate-count sweep: a CSV of every figure, a markdown table, a plot.

The plot has one panel per swept field, gate equivalents on a log axis (with
memories as RAM and as logic) and the paper's 10,000 to 25,000 GE as a band.
"""

from __future__ import annotations

import dataclasses

from gbump.model.config import EngineConfig
from gbump.model.files import output_folder, save_figure, write_csv, write_text

from gbump.testbench.gates.estimate import GLUE, PAPER_RANGE, UNIT_LABELS
from gbump.testbench.gates.sweep import SweepSpec

__all__ = ["rows", "markdown_table", "write_outputs"]


def rows(configs, reports) -> list:
    """One flat dict per configuration: every field, then the figures."""
    out = []
    for cfg, rep in zip(configs, reports):
        row = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
        per_unit = rep.by_unit()
        row.update({
            "digest": cfg.digest(),
            "ge": rep.total.ge, "ff": rep.total.ff, "ram_bits": rep.total.ram_bits,
            "ge_units_sum": rep.hierarchical.ge,
            "ge_memories_as_logic": rep.logic.ge, "ff_memories_as_logic": rep.logic.ff,
            "ice40_lut4": rep.ice40["lut4"], "ice40_carry": rep.ice40["carry"],
            "ice40_ff": rep.ice40["ff"], "ice40_bram": rep.ice40["bram"],
            "in_paper_range": rep.in_paper_range(),
        })
        for unit in [*UNIT_LABELS.values(), GLUE]:
            row[f"ge_{unit.replace(' ', '_').replace('-', '_')}"] = per_unit[unit][0].ge if unit in per_unit else 0.0
        row["rtl_digest"] = rep.rtl_digest
        row["yosys"] = rep.yosys_version
        out.append(row)
    return out


def markdown_table(spec: SweepSpec, table) -> str:
    swept = list(spec.values)
    head = [*swept, "GE", "FF", "RAM bits", "GE, memories as logic", "iCE40 LUT4", "carry", "BRAM",
            f"in {PAPER_RANGE[0]:,}–{PAPER_RANGE[1]:,}"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table:
        cells = [_fmt(r[k]) for k in swept] + [
            f"{r['ge']:,.0f}", f"{r['ff']:,}", f"{r['ram_bits']:,}", f"{r['ge_memories_as_logic']:,.0f}",
            f"{r['ice40_lut4']:,}", f"{r['ice40_carry']:,}", f"{r['ice40_bram']}",
            "yes" if r["in_paper_range"] else "no"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _fmt(value):
    if isinstance(value, bool):
        return "on" if value else "off"
    return str(value)


def write_outputs(spec: SweepSpec, configs, reports, out_dir, base: EngineConfig | None = None) -> dict:
    """Write ``<name>.csv``, ``<name>.md`` and ``<name>.png`` into ``out_dir``; return their paths.

    ``base`` is the configuration the sweep was built on (as for :meth:`SweepSpec.configs`).
    """
    out_dir = output_folder(out_dir)
    table = rows(configs, reports)
    paths = {kind: out_dir / f"{spec.name}.{kind}" for kind in ("csv", "md", "png")}
    write_csv(paths["csv"], table, table[0])
    title = f"# Gate sweep `{spec.name}` ({spec.mode})\n\n"
    write_text(paths["md"], title + markdown_table(spec, table))
    _plot(spec, configs, reports, paths["png"], spec.start(base))
    return paths


def _plot(spec, configs, reports, path, start):
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fields = list(spec.values)
    fig, axes = plt.subplots(1, len(fields), figsize=(3.2 * len(fields), 3.4), sharey=True, squeeze=False)
    for ax, name in zip(axes[0], fields):
        values = spec.values[name]
        ram, logic = _series(spec, configs, reports, name, values, start)
        x = range(len(values))
        ax.axhspan(*PAPER_RANGE, color="0.88", label="paper: 10k–25k GE")
        ax.plot(x, ram, "o-", label="memories as RAM")
        ax.plot(x, logic, "s--", label="memories as logic")
        ax.set_xticks(list(x), [_fmt(v) for v in values])
        ax.set_xlabel(name)
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("NAND2 gate equivalents")
    axes[0][-1].legend(fontsize=7, loc="best")
    fig.suptitle(f"gbump gates: sweep '{spec.name}'")
    fig.tight_layout()
    save_figure(path, fig, dpi=120)
    plt.close(fig)


def _series(spec, configs, reports, name, values, start):
    # "each": the points that differ from the base in this field only. "grid": the
    # mean over every point with the value, so that each field gets one line.
    ram, logic = [], []
    for v in values:
        if spec.mode == "each":
            target = start.replace(**{name: v}).digest()
            picked = [r for c, r in zip(configs, reports) if c.digest() == target]
        else:
            picked = [r for c, r in zip(configs, reports) if getattr(c, name) == v]
        ram.append(sum(r.total.ge for r in picked) / len(picked))
        logic.append(sum(r.logic.ge for r in picked) / len(picked))
    return ram, logic
