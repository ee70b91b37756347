"""Gate-count sweeps: many configurations, synthesized in parallel processes.

A sweep is a TOML file::

    name = "widths"          # optional; default: the file's stem
    mode = "each"            # "each": vary one field at a time around the base
                             # "grid": every combination of the values
    [base]                   # optional: fields every point shares
    n_lights = 2
    [values]                 # one list per swept field
    normal_bits = [6, 8, 10]
    specular_unit = [true, false]

``paper`` and ``accuracy`` are built in (:data:`BUILT_IN`).
:func:`write_outputs` writes a CSV, a markdown table and a PNG plot of gate
equivalents against every swept field.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError

from .gates import GLUE, PAPER_RANGE, UNIT_LABELS, gate_report

__all__ = ["SweepSpec", "PAPER_SWEEP", "ACCURACY_SWEEP", "BUILT_IN", "load_sweep", "parse_sweep", "run_sweep", "rows", "markdown_table",
           "write_outputs"]

MODES = ("each", "grid")


@dataclass(frozen=True)
class SweepSpec:
    """The configurations of a sweep: ``base`` fields plus ``values`` per swept field."""

    name: str
    mode: str
    base: dict
    values: dict
    source: str = "built-in sweep"

    def start(self, base: EngineConfig | None = None) -> EngineConfig:
        """The sweep's centre: ``base`` (default: the built-in configuration) with ``[base]`` applied."""
        return _build(base or EngineConfig(), self.base, self.source, "[base]")

    def configs(self, base: EngineConfig | None = None) -> list:
        """The distinct configurations, in sweep order."""
        start = self.start(base)
        if self.mode == "each":
            points = [{name: v} for name, vals in self.values.items() for v in vals]
        else:
            names = list(self.values)
            points = [dict(zip(names, combo)) for combo in itertools.product(*self.values.values())]
        seen, out = set(), []
        for point in points:
            cfg = _build(start, point, self.source, "[values]")
            if cfg.digest() not in seen:
                seen.add(cfg.digest())
                out.append(cfg)
        return out


PAPER_SWEEP = SweepSpec(
    name="paper", mode="each", base={},
    values={
        "n_lights": [1, 2, 3, 4],
        "normal_bits": [6, 8, 10, 12, 14, 16],
        "power_addr_bits": [6, 7, 8, 9, 10],
        "specular_unit": [True, False],
        "normal_source": ["palette", "direct"],
    })


# The paper's range "depends on the accuracy of B, H, n and colour": every width
# around a narrow one-light engine.
ACCURACY_SWEEP = SweepSpec(
    name="accuracy", mode="each",
    base={"n_lights": 1, "normal_bits": 8, "vector_bits": 8, "color_bits": 8, "intensity_frac_bits": 8,
          "k_bits": 8, "power_data_bits": 8, "power_addr_bits": 6},
    values={
        "n_lights": [1, 4],
        "normal_bits": [6, 8, 10],
        "vector_bits": [8, 12, 16],
        "color_bits": [6, 8, 10],
        "intensity_frac_bits": [8, 10, 12],
        "specular_unit": [True, False],
    })

BUILT_IN = {"paper": PAPER_SWEEP, "accuracy": ACCURACY_SWEEP}


def load_sweep(spec: str) -> SweepSpec:
    """A built-in sweep's name (:data:`BUILT_IN`), or the path of a sweep TOML file."""
    if spec in BUILT_IN:
        return BUILT_IN[spec]
    path = Path(spec)
    try:
        text = path.read_text()
    except OSError as e:
        raise ConfigError(f"{path}: cannot read sweep: {e.strerror}") from None
    return parse_sweep(text, str(path), default_name=path.stem)


def parse_sweep(text: str, source: str = "<string>", default_name: str = "sweep") -> SweepSpec:
    """A :class:`SweepSpec` from TOML text; errors name ``source`` and the key."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{source}: not valid TOML: {e}") from None
    unknown = set(data) - {"name", "mode", "base", "values"}
    if unknown:
        raise ConfigError(f"{source}: unknown key '{sorted(unknown)[0]}' (known keys: name, mode, base, values)")
    name = data.get("name", default_name)
    mode = data.get("mode", "each")
    if not isinstance(name, str) or not name or "/" in name:
        raise ConfigError(f"{source}: key 'name' must be a non-empty string without '/', not {name!r}")
    if mode not in MODES:
        raise ConfigError(f"{source}: key 'mode' must be one of 'each', 'grid', not {mode!r}")
    base, values = data.get("base", {}), data.get("values")
    if not isinstance(base, dict):
        raise ConfigError(f"{source}: 'base' must be a table of configuration fields")
    if not isinstance(values, dict) or not values:
        raise ConfigError(f"{source}: needs a [values] table with at least one field")
    fields = EngineConfig.field_docs()
    for section, table in (("base", base), ("values", values)):
        for key in table:
            if key not in fields:
                raise ConfigError(f"{source}: [{section}] unknown configuration field '{key}'")
    for key, vals in values.items():
        if not isinstance(vals, list) or not vals:
            raise ConfigError(f"{source}: [values] key '{key}' must be a non-empty list, not {vals!r}")
    spec = SweepSpec(name=name, mode=mode, base=base, values=values, source=source)
    spec.configs()  # every point must be a valid configuration
    return spec


def _build(cfg, changes, source, section):
    try:
        return cfg.replace(**changes)
    except ConfigError as e:
        where = ", ".join(f"{k} = {v!r}" for k, v in changes.items())
        raise ConfigError(f"{source}: {section} {where}: {e}") from None


def _report(cfg):
    return gate_report(cfg, jobs=1)


def run_sweep(configs, *, jobs: int = 2, progress=None) -> list:
    """Gate reports of ``configs`` (in their order), ``jobs`` configurations at a time.

    Every configuration is checked against what the RTL can build before any
    synthesis starts, so that a bad point fails the sweep at once.
    """
    from gbump.hdl.rtl_config import rtl_config

    for cfg in configs:
        rtl_config(cfg, "FragmentPipeline")
    reports = [None] * len(configs)
    with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = {pool.submit(_report, cfg): i for i, cfg in enumerate(configs)}
        for future in as_completed(futures):
            reports[futures[future]] = future.result()
            if progress is not None:
                progress()
    return reports


# --- outputs ---------------------------------------------------------------------------------

def _unit_names():
    return [*UNIT_LABELS.values(), GLUE]


def rows(spec: SweepSpec, configs, reports) -> list:
    """One flat dict per configuration: every field, then the figures."""
    out = []
    for cfg, rep in zip(configs, reports):
        row = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
        per_unit = rep.by_unit()
        row.update({
            "digest": cfg.digest(),
            "ge": rep.total.ge, "ff": rep.total.ff, "ram_bits": rep.total.ram_bits,
            "ge_memories_as_logic": rep.logic.ge, "ff_memories_as_logic": rep.logic.ff,
            "ice40_lut4": rep.ice40["lut4"], "ice40_carry": rep.ice40["carry"],
            "ice40_ff": rep.ice40["ff"], "ice40_bram": rep.ice40["bram"],
            "in_paper_range": PAPER_RANGE[0] <= rep.total.ge <= PAPER_RANGE[1],
        })
        for unit in _unit_names():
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
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = rows(spec, configs, reports)
    paths = {kind: out_dir / f"{spec.name}.{kind}" for kind in ("csv", "md", "png")}
    with open(paths["csv"], "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)
    title = f"# Gate sweep `{spec.name}` ({spec.mode})\n\n"
    paths["md"].write_text(title + markdown_table(spec, table))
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
    fig.savefig(path, dpi=120)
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
