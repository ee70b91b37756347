"""Speed of whole frames: the ``bench-torus`` scene in ``fixed`` mode against Mesa llvmpipe.

    python -m gbump.testbench.bench.render [--size 1024] [--frames 5] [--json]

The peer (``shared/peers/llvmpipe_torus.py``) renders the same kind of frame —
the 40,000-triangle torus, sphere-cap map, 4 distant lights, per-pixel in
float on the CPU — through moderngl/EGL. Both are timed in the same run,
the peer before and after the model, and the result is reported as a ratio
to the mean of the two peer runs and to the faster one (machines here are
noisy: never compare against a number written down).
Without moderngl or EGL the peer is skipped with a message and only the
model's times are reported.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

from gbump.model.config import EngineConfig
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import render_scene
from gbump.model.scene.description import load_scene

GOAL_RATIO = 8.0
STAGES = ("geometry", "raster", "stream", "fragment", "compose")


def default_peer() -> Path:
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "shared" / "peers" / "llvmpipe_torus.py"
        if candidate.is_file():
            return candidate
    return Path("/work/shared/peers/llvmpipe_torus.py")


def run_peer(peer: Path, size: int):
    """Milliseconds per frame of the peer, or (None, reason) when it cannot run."""
    if not peer.is_file():
        return None, f"no peer script at {peer}"
    try:
        done = subprocess.run([sys.executable, str(peer), str(size)], capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        return None, "the peer did not finish in 300 s"
    match = re.search(r"median ([0-9.]+) ms/frame", done.stdout)
    if done.returncode != 0 or not match:
        lines = (done.stderr or done.stdout).strip().splitlines()
        reason = lines[-1] if lines else f"exit status {done.returncode}"
        if "moderngl" in reason or "EGL" in reason or "egl" in reason:
            reason += " (needs PyPI moderngl, the 'peer' extra, and Debian libegl1 libgl1-mesa-dri libegl-mesa0)"
        return None, reason
    return float(match.group(1)), done.stdout.strip()


def time_model(size: int, frames: int):
    cfg = EngineConfig()
    scene = load_scene("bench-torus")
    start = time.perf_counter()
    prepared = prepare_scene(scene, cfg)
    assets = time.perf_counter() - start
    render_scene(prepared, cfg, "fixed", (size, size))  # warm-up, as the peer's first frame
    totals, stages, stats = [], {name: [] for name in STAGES}, None
    for _ in range(frames):
        start = time.perf_counter()
        result = render_scene(prepared, cfg, "fixed", (size, size))
        totals.append(time.perf_counter() - start)
        for name in STAGES:
            stages[name].append(result.timings.get(name, 0.0))
        stats = result.stats
    return {
        "assets_s": assets,
        "frame_ms": statistics.median(totals) * 1e3,
        "stages_ms": {name: statistics.median(values) * 1e3 for name, values in stages.items()},
        "fragments": stats["fragments"],
        "triangles_drawn": stats["drawn"],
        "triangles": stats["triangles"],
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1024, help="frame width and height (default 1024)")
    parser.add_argument("--frames", type=int, default=5, help="timed frames of the model (median)")
    parser.add_argument("--peer", type=Path, default=Path(os.environ.get("GBUMP_PEER", default_peer())))
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    before, note = run_peer(args.peer, args.size)
    model = time_model(args.size, args.frames)
    after = run_peer(args.peer, args.size)[0] if before is not None else None
    report = {"size": args.size, "model": model, "goal_ratio": GOAL_RATIO}
    if before is None:
        report["peer"] = {"skipped": note}
    else:
        runs = [t for t in (before, after) if t is not None]
        peer_ms = statistics.mean(runs)
        report["peer"] = {"frame_ms": peer_ms, "runs_ms": runs, "info": note}
        report["ratio"] = model["frame_ms"] / peer_ms
        report["ratio_to_fastest_peer_run"] = model["frame_ms"] / min(runs)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        _print(report)
    return 0


def _print(report):
    m = report["model"]
    print(f"bench-torus {report['size']}x{report['size']} fixed: {m['triangles']} triangles "
          f"({m['triangles_drawn']} drawn), {m['fragments']} fragments")
    print(f"  model: {m['frame_ms']:.1f} ms/frame (median), assets once {m['assets_s'] * 1e3:.0f} ms")
    total = sum(m["stages_ms"].values()) or 1.0
    for name, ms in m["stages_ms"].items():
        print(f"    {name:>9}: {ms:7.1f} ms  {ms / total:6.1%}")
    peer = report["peer"]
    if "skipped" in peer:
        print(f"  peer skipped: {peer['skipped']}")
        return
    print(f"  llvmpipe peer: {peer['frame_ms']:.1f} ms/frame (runs before and after: "
          f"{', '.join(f'{t:.1f}' for t in peer['runs_ms'])})")
    verdict = "within" if report["ratio"] <= report["goal_ratio"] else "outside"
    print(f"  ratio model/peer: {report['ratio']:.2f}x ({verdict} the {report['goal_ratio']:g}x goal); "
          f"against the faster peer run {report['ratio_to_fastest_peer_run']:.2f}x")


if __name__ == "__main__":
    sys.exit(main())
