"""Functional coverage of a co-simulation: which behaviours a set of runs exercised.

A bin is a named count; a run *reaches* it when the count is above zero.
The bins of one configuration (units and modes it lacks have no bins):

- ``lights_used_k``: fragments with k enabled light slots, k = 0..n_lights;
- ``slot_i_enabled``: fragments with light slot i enabled;
- one bin per saturation or clamp event of the fragment stage
  (``gbump.model.spec.fragment.STAT_NAMES``): B·L < 0 and B·L > 1, B·H < 0, the
  power address past the last entry, k above 1.0, the lit colour and the
  final colour above the colour maximum (the last only in the paper's order
  with a specular unit: nothing else is added after the texture multiply);
- ``skipped_unperturbed`` (with ``skip_unperturbed``);
- ``diffuse_switched_off``, ``specular_switched_off`` (each unit the engine
  has) and ``units_switched_off`` (every unit off: one cycle), with ``unit_switch``;
- ``power_table_reloads`` and ``palette_reloads``: loads between triangles,
  after the first load of a run;
- ``input_stall_cycles``, ``input_wait_cycles`` (the RTL held ``frag.ready``
  low) and ``output_stall_cycles``.

The arithmetic bins count the fragment stage's events on the very stream the
RTL ran, from the model (the RTL has no port that shows them; a run whose
images are equal computed them alike), as the stage's driver counts them
while it computes the colours (``slots_enabled``, ``lights_enabled`` and
the events of its ``stats``). The protocol bins are the engine's
own counters.
"""

from __future__ import annotations

from gbump.model.config import EngineConfig
from gbump.testbench.simulation.protocol import EngineResult

__all__ = ["coverage_bins", "measure_coverage", "merge", "missing"]

# Each arithmetic event and whether a configuration can have it at all: only the
# paper's order with a specular unit adds anything after the texture multiply.
_ARITHMETIC = {
    "diffuse_clamp_zero": lambda cfg: cfg.diffuse_unit,
    "diffuse_clamp_one": lambda cfg: cfg.diffuse_unit,
    "specular_clamp_zero": lambda cfg: cfg.specular_unit,
    "power_addr_clamp": lambda cfg: cfg.specular_unit,
    "diffuse_saturate": lambda cfg: True,
    "final_saturate": lambda cfg: cfg.specular_unit and cfg.pipeline_order == "diffuse-texture-specular",
}


def coverage_bins(cfg: EngineConfig) -> list[str]:
    """Every bin name of ``cfg``, in report order."""
    bins = [f"lights_used_{k}" for k in range(cfg.n_lights + 1)]
    bins += [f"slot_{i}_enabled" for i in range(cfg.n_lights)]
    bins += [name for name, possible in _ARITHMETIC.items() if possible(cfg)]
    if cfg.skip_unperturbed:
        bins.append("skipped_unperturbed")
    if cfg.unit_switch:
        bins += [f"{unit}_switched_off" for unit in cfg.units]
        bins.append("units_switched_off")
    if cfg.specular_unit:
        bins.append("power_table_reloads")
    if cfg.normal_source == "palette":
        bins.append("palette_reloads")
    bins += ["input_stall_cycles", "input_wait_cycles", "output_stall_cycles"]
    return bins


def measure_coverage(cfg: EngineConfig, stage_stats: dict, result: EngineResult) -> dict:
    """The bin counts of one run: ``stage_stats`` from ``fragment_stage_fixed(stream, stats)``
    (or the fast stage's, which are the same), ``result`` the engine's."""
    counts = dict.fromkeys(coverage_bins(cfg), 0)
    for k, fragments in enumerate(stage_stats["lights_enabled"]):
        counts[f"lights_used_{k}"] = int(fragments)
    for i, fragments in enumerate(stage_stats["slots_enabled"]):
        counts[f"slot_{i}_enabled"] = int(fragments)
    for name in counts:
        if name in _ARITHMETIC or name == "skipped_unperturbed" or name.endswith("_switched_off"):
            counts[name] = int(stage_stats[name])
    c = result.counters
    if "power_table_reloads" in counts:
        counts["power_table_reloads"] = max(c["power_reloads"] - 1, 0)
    if "palette_reloads" in counts:
        counts["palette_reloads"] = max(c["palette_reloads"] - 1, 0)
    for name in ("input_stall_cycles", "input_wait_cycles", "output_stall_cycles"):
        counts[name] = c[name]
    return counts


def merge(*reports: dict) -> dict:
    """Bin-wise sums of several runs' counts."""
    total: dict = {}
    for report in reports:
        for name, value in report.items():
            total[name] = total.get(name, 0) + value
    return total


def missing(counts: dict) -> list[str]:
    """The bins no run reached."""
    return [name for name, value in counts.items() if value == 0]
