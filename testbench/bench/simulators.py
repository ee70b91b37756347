"""One frame on every simulator: cycles per second and wall time (the speed table of docs/verification.md).

    gbump bench simulators [--scene teapot-mexican-hat] [--size 64x64] [--stall 0.3]
                           [--seed 1] [--json]

Renders the scene with the model (``fixed``), exports its vectors
(``gbump vectors``) and runs the same stream, with the same stall pattern, on:
pysim, the Verilator harness, ``tb.v`` on Verilator ``--binary`` and on
Icarus, and the cocotb kit on Icarus and on Verilator. Every run must report
the same cycle count. Per simulator: the build (compile; the cached build
counts 0 when found) and the run (one frame: driving, simulating, collecting
the colours), apart, and clock cycles per second of the run. Simulators that
are not installed are listed as such.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from gbump.model.config import EngineConfig
from gbump.model.pipeline.render import render_scene
from gbump.model.scene.description import load_scene

from gbump.testbench.export.vectors import export_vectors
from gbump.testbench.simulation.cosim import make_engine
from gbump.testbench.simulation.stalls import StallPattern
from gbump.testbench.tools import find_tool, tool

__all__ = ["measure", "run"]

def _engine(name, cfg, stream, stalls) -> dict:
    start = time.perf_counter()
    engine = make_engine(name, cfg)
    built = time.perf_counter() - start
    result = engine.run(stream, stalls=stalls)
    return {"cycles": result.cycles, "build": built, "run": result.seconds}


def _timed(command, cwd) -> tuple[float, str]:
    start = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, command))} failed: {done.stdout[-500:]} {done.stderr[-500:]}")
    return time.perf_counter() - start, done.stdout


def _cycles(output: str) -> int:
    line = next(line for line in output.splitlines() if line.startswith("COUNTERS "))
    if not any(line.startswith("PASS") for line in output.splitlines()):
        raise RuntimeError(f"tb.v did not pass: {output[-500:]}")
    return int(line.split()[1].split("=")[1])


def _tb_icarus(folder: Path) -> dict:
    built, _ = _timed([tool("iverilog"), "-g2005", "-o", "sim.vvp", "tb.v", "gbump_fragment_pipeline.v"], folder)
    ran, output = _timed([tool("vvp"), "-n", "sim.vvp"], folder)
    return {"cycles": _cycles(output), "build": built, "run": ran}


def _tb_verilator(folder: Path) -> dict:
    built, _ = _timed([tool("verilator-cli"), "--binary", "-j", "2", "--top-module", "tb", "--timescale", "1ns/1ps",
                       "-Wno-fatal", "-Wno-lint", "-Wno-style", "--Mdir", "obj_dir", "-o", "tb_sim",
                       "tb.v", "gbump_fragment_pipeline.v"], folder)
    ran, output = _timed(["./obj_dir/tb_sim"], folder)
    return {"cycles": _cycles(output), "build": built, "run": ran}


def measure(scene: str, size, stall: float, seed: int) -> dict:
    cfg = EngineConfig()
    render = render_scene(load_scene(scene), cfg, "fixed", size, skip=True)
    stream = render.stream
    stalls = StallPattern(seed, stall, stall)
    icarus = find_tool("iverilog") is not None
    rows = {}
    with tempfile.TemporaryDirectory(prefix="gbump-speed-") as tmp:
        folder = Path(tmp)
        export_vectors(stream, folder, stalls, f"{scene} {size[0]}x{size[1]}")
        runs = [("pysim", lambda: _engine("pysim", cfg, stream, stalls)),
                ("verilator harness", lambda: _engine("verilator", cfg, stream, stalls)),
                ("tb.v on Verilator --binary", lambda: _tb_verilator(folder)),
                ("tb.v on Icarus", lambda: _tb_icarus(folder) if icarus else None),
                ("cocotb on Icarus", lambda: _engine("icarus", cfg, stream, stalls) if icarus else None),
                ("cocotb on Verilator", lambda: _engine("cocotb-verilator", cfg, stream, stalls))]
        for name, run in runs:
            rows[name] = run()
            print(f"{name}: {rows[name]}", file=sys.stderr, flush=True)
    cycles = {row["cycles"] for row in rows.values() if row}
    if len(cycles) != 1:
        raise RuntimeError(f"the simulators disagree on the cycle count: {cycles}")
    for row in rows.values():
        if row:
            row["cycles_per_second"] = row["cycles"] / row["run"]
    return {"scene": scene, "size": list(size), "stall": stall, "seed": seed, "fragments": len(stream.fragments),
            "cycles": cycles.pop(), "simulators": rows}


def format_table(report: dict) -> str:
    lines = ["| simulator | build (s) | one frame (s) | cycles/s |", "| --- | --- | --- | --- |"]
    for name, row in report["simulators"].items():
        if row is None:
            lines.append(f"| {name} | not installed | | |")
        else:
            lines.append(f"| {name} | {row['build']:.1f} | {row['run']:.2f} | {row['cycles_per_second']:,.0f} |")
    return "\n".join(lines)


def run(args) -> int:
    """``gbump bench simulators``: ``args.scene``, ``size``, ``stall``, ``seed``, ``json``."""
    w, h = args.size
    report = measure(args.scene, (w, h), args.stall, args.seed)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"{args.scene} {w}x{h}, stalls {args.stall} (seed {args.seed}): {report['fragments']} fragments, "
              f"{report['cycles']} clock cycles on every simulator; {os.cpu_count()} cores")
        print(format_table(report))
    return 0

