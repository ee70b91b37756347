"""The paper's future work measured: constant against interpolated half and light vectors.

    gbump bench vectors [--size WxH] [--scenes A,B] [--config FILE] [--gates] [--json]

Renders every built-in figure scene with the fixed engine in three
configurations — the paper's constant L and H per triangle, interpolated H,
interpolated L and H (``half_vector`` / ``light_vector = "interpolated"``) —
and reports each one's error against the ``ideal`` rendering, the share of
flat-shaded triangles (``gbump.model.gallery.figures``), and, with ``--gates``, the
gate equivalents of the RTL that configuration generates (the headline of
``gbump gates --config FILE``: flattened, memories as RAM). Prints the two markdown tables of
``docs/benchmarks.md``, "Future work: interpolated vectors".
"""

from __future__ import annotations

import json
import math

from gbump.model.config import EngineConfig
from gbump.model.metrics import compare_images
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import build_frame, render_frame
from gbump.model.scene.description import BUILTIN_SCENES, load_scene

__all__ = ["VARIANTS", "FIGURE_SCENES", "variant_configs", "measure", "gate_column", "format_table", "run"]

VARIANTS = {
    "constant": {},
    "interpolated H": {"half_vector": "interpolated"},
    "interpolated L and H": {"half_vector": "interpolated", "light_vector": "interpolated"},
}
FIGURE_SCENES = tuple(name for name in BUILTIN_SCENES if name != "bench-torus")


def variant_configs(base: EngineConfig) -> dict:
    return {name: base.replace(**changes) for name, changes in VARIANTS.items()}


def measure(scene_name: str, cfg: EngineConfig, size) -> dict:
    """The fixed rendering of one scene against its ideal: metrics and flat-shaded triangles."""
    from gbump.model.gallery.figures import claims

    frame = build_frame(prepare_scene(load_scene(scene_name), cfg), size=size)
    fixed, ideal = render_frame(frame, "fixed"), render_frame(frame, "ideal")
    metrics = compare_images(fixed.image, ideal.image, fixed.color_max, None, fixed.covered())
    metrics["flat_triangles"] = claims(fixed, ideal)["flat_triangles"]
    return metrics


def gate_column(cfg: EngineConfig, synthesize: bool):
    """The gate equivalents of ``cfg``'s RTL (a number), "-" without synthesis."""
    if not synthesize:
        return "-"
    from gbump.testbench.gates.estimate import gate_report

    return gate_report(cfg, flows=("flat",)).total.ge


def format_table(rows, gates: dict) -> str:
    """The error table (scene × variant) and the gate table (variant, against the paper's constant vectors)."""
    lines = ["| scene | vectors | PSNR dB, covered | mean LSB, covered | max LSB | flat-shaded triangles |",
             "|---|---|---|---|---|---|"]
    for scene, variant, m in rows:
        m = {**m, **m["covered"]}
        psnr = "inf" if math.isinf(m["psnr_db"]) else f"{m['psnr_db']:.2f}"
        lines.append(f"| {scene} | {variant} | {psnr} | {m['mean_abs_lsb']:.3f} | {m['max_abs_lsb']:.1f} "
                     f"| {100 * m['flat_triangles']:.1f} % |")
    lines += ["", "| vectors | gates (GE) | against constant |", "|---|---|---|"]
    paper = gates.get("constant")
    for variant, ge in gates.items():
        if isinstance(ge, (int, float)):
            ratio = f"× {ge / paper:.2f}" if isinstance(paper, (int, float)) and paper else "-"
            lines.append(f"| {variant} | {ge:,.0f} | {ratio} |")
        else:
            lines.append(f"| {variant} | {ge} | - |")
    return "\n".join(lines) + "\n"


def run(args, base: EngineConfig) -> int:
    """``gbump bench vectors``: ``args.size``, ``scenes`` (A,B; None: :data:`FIGURE_SCENES`), ``gates``, ``json``."""
    configs = variant_configs(base)
    scenes = args.scenes.split(",") if args.scenes else FIGURE_SCENES
    rows = [(scene, variant, measure(scene, cfg, args.size)) for scene in scenes for variant, cfg in configs.items()]
    gates = {variant: gate_column(cfg, args.gates) for variant, cfg in configs.items()}
    if args.json:
        print(json.dumps({"size": list(args.size), "gates": gates,
                          "rows": [{"scene": s, "vectors": v, **{k: (None if isinstance(x, float) and math.isinf(x)
                                                                      else x) for k, x in m.items()}}
                                   for s, v, m in rows]}, indent=2))
    else:
        print(format_table(rows, gates), end="")
    return 0

