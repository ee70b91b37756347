"""Speed of whole frames against Mesa llvmpipe, co-verification's rate and peak memory, in one run.

    gbump bench render [--size 1024] [--frames 5] [--memory 1024,4096,8192] [--no-cosim] [--palette PATTERNS]
                       [--peer FILE] [--json]

The peer (``shared/peers/llvmpipe_torus.py``) renders the same kind of frame —
the 40,000-triangle torus, sphere-cap map, 4 distant lights, per-pixel in
float on the CPU — through moderngl/EGL. In one run, on ``bench-torus``:

- the peer's frame, before and after everything else (machines here are
  noisy: every figure is a ratio to the mean of the two peer runs);
- the model's frame as ``gbump render`` computes it (fixed, skipping on,
  shading the visible fragments; assets prepared once, median of
  ``--frames``), and its stages;
- the whole ``gbump render`` process (median of three, after one that fills
  the asset, bound and bytecode caches), start-up and imports included;
- its start-up: from the process's start to its first work, the scene's
  assets (median of nine, warm), and by turns with it a process that
  imports NumPy alone, the floor it stands on;
- ``gbump cosim`` at the same size as a whole process (median of three):
  fragment-light cycles per second end to end, first with the model's stream cached from an
  earlier run (the repeated co-simulation) and the RTL's share of it;
- the peak resident memory of ``gbump render`` at each ``--memory`` size;
- the palette build of a 4096² bump map of each ``--palette`` pattern
  (default sphere-caps, the benchmark's map; mexican-hat has a distinct
  normal at nearly every texel).

Without moderngl or EGL the peer is left out with the reason, and the
ratios with it.
"""

from __future__ import annotations

import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

GOALS = {"frame": 3.0, "process": 6.0, "startup_s": 0.3, "cosim_cycles_per_s": 2e6, "peak_8192_bytes": 4e9,
         "palette_4096_s": 5.0}
STAGES = ("geometry", "raster", "stream", "fragment", "compose")


def default_peer() -> Path | None:
    """The peer script: ``$GBUMP_PEER``, else ``shared/peers/llvmpipe_torus.py`` in a folder above
    this checkout; None when there is neither."""
    if os.environ.get("GBUMP_PEER"):
        return Path(os.environ["GBUMP_PEER"])
    for parent in Path(__file__).resolve().parents:
        candidate = parent / "shared" / "peers" / "llvmpipe_torus.py"
        if candidate.is_file():
            return candidate
    return None


def run_peer(peer: Path | None, size: int):
    """Milliseconds per frame of the peer, or (None, reason) when it cannot run."""
    if peer is None:
        return None, "no peer script (set GBUMP_PEER to llvmpipe_torus.py)"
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
    """The model's frame as ``gbump render`` computes it, median of ``frames`` after a warm-up."""
    from gbump.model.config import EngineConfig
    from gbump.model.pipeline.prepare import prepare_scene
    from gbump.model.pipeline.visible import render_visible
    from gbump.model.scene.description import load_scene

    start = time.perf_counter()
    prepared = prepare_scene(load_scene("bench-torus"), EngineConfig())
    assets = time.perf_counter() - start
    # As gbump render calls it: the image alone (keep=False).
    render_visible(prepared, (size, size), skip=True, keep=False)   # warm-up, as the peer's first frame
    totals, stages, stats = [], {name: [] for name in STAGES}, None
    for _ in range(frames):
        start = time.perf_counter()
        result = render_visible(prepared, (size, size), skip=True, keep=False)
        totals.append(time.perf_counter() - start)
        for name in STAGES:
            stages[name].append(result.timings.get(name, 0.0))
        stats = result.stats
    return {
        "assets_s": assets,
        "frame_ms": statistics.median(totals) * 1e3,
        "stages_ms": {name: statistics.median(values) * 1e3 for name, values in stages.items()},
        "fragments": stats["fragments"],
        "shaded": stats["shaded"],
        "triangles_drawn": stats["drawn"],
        "triangles": stats["triangles"],
    }


def _gbump(*words):
    return [sys.executable, "-m", "gbump", *words]


def time_process(size: int, runs: int = 3):
    """Wall seconds of the whole ``gbump render`` process (median), after one that fills the caches."""
    command = _gbump("render", "bench-torus", "--size", f"{size}x{size}", "--json")
    _child(command)
    times = [_child(command)[0] for _ in range(runs)]
    return {"process_s": statistics.median(times), "runs_s": times}


# The child of :func:`time_startup`: ``gbump`` as its command runs it, ended at the render's first
# work (``prepare_scene``, the scene's assets) with the time printed. The module is patched as the
# command itself imports it, so that the child loads nothing ahead of the command, in the
# command's order and with its collector setting (cli/__main__.py).
_TO_FIRST_WORK = """
import os, sys, time
def first_work(*args, **kwargs):
    print(time.time(), flush=True)
    os._exit(0)
class Probe:
    def find_spec(self, name, path=None, target=None):
        if name != "gbump.model.pipeline.prepare":
            return None
        sys.meta_path.remove(self)
        spec = next(s for s in (f.find_spec(name, path, target) for f in sys.meta_path) if s is not None)
        load = spec.loader.exec_module
        def patched(module):
            load(module)
            module.prepare_scene = first_work
        spec.loader.exec_module = patched
        return spec
sys.meta_path.insert(0, Probe())
sys.argv = ["gbump", *sys.argv[1:]]
from gbump.__main__ import cli
cli()
"""


# The floor start-up stands on: Python and NumPy alone, to their first line.
_NUMPY_ALONE = """
import time, numpy
print(time.time(), flush=True)
"""


def time_startup(size: int, runs: int = 9):
    """Seconds from the start of a ``gbump render`` process to its first work (median of
    ``runs``, after one that fills the bytecode cache), and each run's; beside them, by turns,
    those of a process that imports NumPy alone."""

    def once(command):
        start = time.time()
        return float(_child(command)[2]) - start   # the child prints the time of its first work

    with tempfile.TemporaryDirectory() as folder:   # the image is never written: the child ends first
        command = [sys.executable, "-c", _TO_FIRST_WORK, "render", "bench-torus", "--size", f"{size}x{size}",
                   "-o", str(Path(folder) / "frame.png")]
        alone = [sys.executable, "-c", _NUMPY_ALONE]
        once(command)
        times, floor = [], []
        for _ in range(runs):
            times.append(once(command))
            floor.append(once(alone))
    return {"startup_s": statistics.median(times), "runs_s": times,
            "numpy_s": statistics.median(floor), "numpy_runs_s": floor}


def _warm_environment() -> dict:
    """This process's environment for a warm child: Python's bytecode cache written and read, as
    an installed ``gbump`` runs. Without it (``PYTHONDONTWRITEBYTECODE`` set) every child compiles
    each of the project's modules again, a few tenths of a second that no user's run spends."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _child(command):
    """(wall seconds, peak resident bytes, stdout) of one child process.

    ``os.wait4`` gives the child's own peak (``getrusage(RUSAGE_CHILDREN)`` would
    give the largest of every child so far).
    """
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.perf_counter()
        child = subprocess.Popen(command, stdout=out, stderr=err, text=True, env=_warm_environment())
        _, status, usage = os.wait4(child.pid, 0)
        seconds = time.perf_counter() - start
        child.returncode = code = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        text, errors = out.read(), err.read()
    if code not in (0, 1):
        last = (errors or text).strip().splitlines()[-1:] or [f"exit status {code}"]
        raise RuntimeError(f"{' '.join(command[2:])}: {last[0]}")
    return seconds, int(usage.ru_maxrss) * 1024, text


def time_cosim(size: int, runs: int = 3):
    """``gbump cosim bench-torus`` as a whole process: fragment-light cycles per second end to end
    (the median of ``runs`` after one that builds or finds the engine and caches the model's stream
    and the packed words, which the later runs' head starts begin on)."""
    command = _gbump("cosim", "bench-torus", "--size", f"{size}x{size}", "--json", "--stall", "0")
    first_s, _, out = _child(command)
    first = json.loads(out)
    timed = sorted(((seconds, json.loads(out)) for seconds, _, out in (_child(command) for _ in range(runs))),
                   key=lambda run: run[0])
    again_s, again = timed[len(timed) // 2]
    cycles = again["light_cycles"]
    return {"light_cycles": cycles, "cycles": again["cycles"], "equal": again["equal"] and first["equal"],
            "first_s": first_s, "first_model_s": first["seconds"]["render"],
            "process_s": again_s, "model_s": again["seconds"]["render"], "rtl_s": again["seconds"]["engine"],
            "model_cached": again["model_cached"], "head_start": again["head_start"],
            "cycles_per_s": cycles / again_s, "first_cycles_per_s": cycles / first_s,
            "rtl_cycles_per_s": cycles / again["seconds"]["engine"], "runs_s": [t for t, _ in timed]}


def peak_memory(sizes):
    """Peak resident bytes and wall seconds of ``gbump render bench-torus`` at each size."""
    out = {}
    for size in sizes:
        seconds, peak, _ = _child(_gbump("render", "bench-torus", "--size", f"{size}x{size}", "--json"))
        out[str(size)] = {"peak_bytes": peak, "seconds": seconds}
    return out


def time_palettes(patterns, side: int = 4096):
    """Seconds of ``build_palette`` (the default engine's) of a ``side``² map of each pattern, with
    the map's distinct normals; the map itself is made before the clock starts."""
    from gbump.model.config import EngineConfig
    from gbump.model.scene.heightfield import height_field, normals_from_heights
    from gbump.model.spec.palette import _groups, build_palette

    out = {}
    for pattern in patterns:
        normals = normals_from_heights(height_field(pattern, side, side, {}, "bump"))
        distinct = len(_groups(np.ascontiguousarray(normals.reshape(-1, 3)).view(np.uint64))[0])
        start = time.perf_counter()
        build_palette(EngineConfig(), normals)
        out[pattern] = {"seconds": time.perf_counter() - start, "side": side, "distinct_normals": distinct}
    return out


def measure(size: int, frames: int, peer: Path, memory_sizes, cosim: bool = True,
            palettes=("sphere-caps",)) -> dict:
    before, note = run_peer(peer, size)
    report = {"size": size, "goals": GOALS, "model": time_model(size, frames), "process": time_process(size),
              "startup": time_startup(size)}
    if cosim:
        report["cosim"] = time_cosim(size)
    report["memory"] = peak_memory(memory_sizes)
    report["palette"] = time_palettes(palettes)
    after = run_peer(peer, size)[0] if before is not None else None
    if before is None:
        report["peer"] = {"skipped": note}
        return report
    runs = [t for t in (before, after) if t is not None]
    peer_ms = statistics.mean(runs)
    report["peer"] = {"frame_ms": peer_ms, "runs_ms": runs, "info": note}
    report["ratio"] = {"frame": report["model"]["frame_ms"] / peer_ms,
                       "process": report["process"]["process_s"] * 1e3 / peer_ms,
                       "frame_to_fastest_peer_run": report["model"]["frame_ms"] / min(runs)}
    return report


def run(args) -> int:
    """``gbump bench render``: ``args.size``, ``frames``, ``peer`` (None: :func:`default_peer`), ``memory``,
    ``no_cosim``, ``palette``, ``json``."""
    report = measure(args.size, args.frames, args.peer or default_peer(), args.memory, not args.no_cosim,
                     args.palette)
    print(json.dumps(report, indent=2) if args.json else "\n".join(table(report)))
    return 0


def table(report) -> list[str]:
    """The report as the Markdown table of ``docs/benchmarks.md``."""
    m, size = report["model"], report["size"]
    peer = report["peer"]
    ratio = report.get("ratio")
    lines = [f"bench-torus {size}x{size}: {m['triangles']} triangles ({m['triangles_drawn']} drawn), "
             f"{m['fragments']} fragments in the stream, {m['shaded']} shaded",
             "", "| measurement | value | goal |", "| --- | --- | --- |"]
    if "skipped" in peer:
        lines.append(f"| llvmpipe | left out: {peer['skipped']} | |")
    else:
        lines.append(f"| llvmpipe frame (runs {', '.join(f'{t:.1f}' for t in peer['runs_ms'])} ms) | "
                     f"{peer['frame_ms']:.1f} ms | |")
    stages = ", ".join(f"{k} {v:.0f}" for k, v in m["stages_ms"].items())
    lines.append(f"| model frame (median of runs; {stages} ms) | {m['frame_ms']:.1f} ms"
                 + (f", **{ratio['frame']:.2f}×** llvmpipe" if ratio else "") + f" | ≤ {GOALS['frame']:g}× |")
    p = report["process"]
    lines.append(f"| whole `gbump render` process (median of 3, warm) | {p['process_s'] * 1e3:.0f} ms"
                 + (f", **{ratio['process']:.2f}×** llvmpipe" if ratio else "") + f" | ≤ {GOALS['process']:g}× |")
    if "startup" in report:
        u = report["startup"]["runs_s"]
        lines.append(f"| its start-up to the first work, median of {len(u)} warm ({min(u):.3f} to {max(u):.3f} s) | "
                     f"{report['startup']['startup_s']:.3f} s | ≤ {GOALS['startup_s']:g} s |")
        f = report["startup"]["numpy_runs_s"]
        lines.append(f"| beside it, Python importing NumPy alone, to its first line ({min(f):.3f} to {max(f):.3f} s) | "
                     f"{report['startup']['numpy_s']:.3f} s | |")
    c = report.get("cosim")
    if c:
        lines.append(f"| `gbump cosim` process, model's stream cached, head start {c['head_start']}, "
                     f"median of {len(c['runs_s'])} "
                     f"({c['light_cycles']:,} fragment-light cycles; "
                     f"model {c['model_s']:.2f} s, RTL {c['rtl_s']:.2f} s of {c['process_s']:.2f} s) | "
                     f"**{c['cycles_per_s'] / 1e6:.2f} M cycles/s** (RTL alone {c['rtl_cycles_per_s'] / 1e6:.2f} M) "
                     f"| ≥ {GOALS['cosim_cycles_per_s'] / 1e6:g} M |")
        lines.append(f"| `gbump cosim` process, first run (model {c['first_model_s']:.2f} s of {c['first_s']:.2f} s) | "
                     f"{c['first_cycles_per_s'] / 1e6:.2f} M cycles/s | |")
    for n, entry in report["memory"].items():
        goal = f"< {GOALS['peak_8192_bytes'] / 1e9:g} GB" if n == "8192" else ""
        lines.append(f"| peak memory, `gbump render` {n}² ({entry['seconds']:.1f} s) | "
                     f"{entry['peak_bytes'] / 1e9:.2f} GB | {goal} |")
    for pattern, entry in report.get("palette", {}).items():
        goal = f"≤ {GOALS['palette_4096_s']:g} s" if entry["side"] == 4096 else ""
        lines.append(f"| palette build, {pattern} {entry['side']}² ({entry['distinct_normals']:,} distinct normals) | "
                     f"{entry['seconds']:.2f} s | {goal} |")
    return lines

