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
:func:`gates_tables.write_outputs` turns the reports into a CSV, a markdown
table and a plot.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError
from gbump.model.toml_cache import parse_toml

from gbump.testbench.executor import Executor
from gbump.testbench.gates.estimate import gate_report

__all__ = ["SweepSpec", "PAPER_SWEEP", "ACCURACY_SWEEP", "BUILT_IN", "load_sweep", "parse_sweep", "run_sweep"]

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
    base={"n_lights": 1, "normal_bits": 8, "vector_bits": 8, "light_bits": 8, "color_bits": 8, "intensity_frac_bits": 8,
          "power_data_bits": 8, "power_addr_bits": 6},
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
    data = parse_toml(text, source, ConfigError)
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


def _report(job):
    cfg, use_cache = job
    return gate_report(cfg, jobs=1, use_cache=use_cache)


def run_sweep(configs, *, jobs: int = 2, scheduler: str | None = None, use_cache: bool = True,
              progress=None) -> list:
    """Gate reports of ``configs`` (in their order), ``jobs`` local processes at a time or on the
    Dask cluster at ``scheduler`` (:class:`gbump.testbench.executor.Executor`).

    The first failure stops the sweep: configurations not yet started are dropped.
    """
    with Executor(jobs, scheduler) as executor:
        return executor.map(_report, [(cfg, use_cache) for cfg in configs],
                            progress=None if progress is None else lambda _i, _report: progress())
