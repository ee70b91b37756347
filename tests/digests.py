"""Digests of everything the engine produces: images, fragment streams, cycle counts, RTL.

A refactoring must leave every one of them the same; a change of numerics
changes some on purpose and rewrites ``tests/digests.json`` in the same
commit (``make digests``, i.e. ``python tests/digests.py --update``), so that
the diff of that file shows what the change touched.

What is digested:

- every built-in scene at :data:`SIZES`, in ``fixed`` and ``float`` (:data:`RUNS`): the
  image, the fragment stream (every field of the triangle and fragment
  records, the power tables, the palette) and the fixed stage's event
  counts; ``fixed`` also with ``skip`` (the culled stream and the fast stage);
- the Verilator engine's cycle count and counters on :data:`CYCLE_SCENES`,
  without and with stalls;
- the RTLIL of the fragment pipeline in :data:`RTL_CONFIGS` (without source
  locations): equal RTLIL gives equal gate figures. It also changes when only
  a net's name does; ``gbump gates`` then shows whether the figures moved.

Stream fields are digested value by value (cast to int64 or float64), so a
record's field order or storage width does not matter, only what it holds.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import build_frame, render_frame
from gbump.model.scene.description import BUILTIN_SCENES, load_scene

REFERENCE = Path(__file__).with_name("digests.json")
SIZES = ((64, 64), (96, 96))
# (mode, skip) of each rendering digested.
RUNS = (("fixed", False), ("float", False), ("fixed", True))
CYCLE_SCENES = ("torus-spheres", "flat-artifact")
CYCLE_SIZE = (64, 64)
STALLS = {"none": (0, 0.0), "stalled": (7, 0.3)}
RTL_CONFIGS = {
    "default": {},
    "interpolated": {"light_vector": "interpolated", "half_vector": "interpolated"},
}


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for array in arrays:
        array = np.asarray(array)
        kind = np.float64 if array.dtype.kind == "f" else np.int64
        array = np.ascontiguousarray(array, dtype=kind)
        h.update(repr(array.shape).encode())
        h.update(array.tobytes())
    return h.hexdigest()[:16]


def _records(prefix: str, records: np.ndarray) -> dict:
    return {f"{prefix}.{name}": _digest(records[name]) for name in sorted(records.dtype.names)}


def render_digests(name: str, cfg: EngineConfig) -> dict:
    """Digests of one scene at every size and mode."""
    prepared = prepare_scene(load_scene(name), cfg)
    out = {}
    for size in SIZES:
        frame = build_frame(prepared, size=size)
        for mode, skip in RUNS:
            result = render_frame(frame, mode, skip)
            entry = {"image": _digest(result.image)}
            stream = result.stream if mode == "fixed" else result.float_stream
            entry.update(_records("triangles", stream.triangles))
            entry.update(_records("fragments", stream.fragments))
            if mode == "fixed":
                entry["power_tables"] = _digest(stream.power_tables)
                entry["palette"] = "none" if stream.palette is None else _digest(stream.palette)
                entry["stage"] = result.stats["stage"]
            out[render_key(name, size, mode, skip)] = entry
    return out


def render_key(name: str, size, mode: str, skip: bool) -> str:
    return f"{name}/{size[0]}x{size[1]}/{mode}{'-skip' if skip else ''}"


def cycle_digests(cfg: EngineConfig) -> dict:
    """Cycle counts and counters of the Verilator engine on :data:`CYCLE_SCENES`."""
    from gbump.testbench.simulation.cosim import cosim_scene, make_engine
    from gbump.testbench.simulation.stalls import StallPattern

    engine = make_engine("verilator", cfg)
    out = {}
    for name in CYCLE_SCENES:
        scene = load_scene(name)
        for label, (seed, prob) in STALLS.items():
            report = cosim_scene(scene, cfg, CYCLE_SIZE, engine, StallPattern(seed, prob, prob))
            if not report.equal:
                raise AssertionError(f"{name}: the RTL's frame differs from the model's")
            out[f"{name}/{CYCLE_SIZE[0]}x{CYCLE_SIZE[1]}/{label}"] = dict(report.result.counters)
    return out


def rtl_digests() -> dict:
    """The RTLIL digest of the fragment pipeline in each of :data:`RTL_CONFIGS`."""
    from gbump.hdl.top import FragmentPipeline
    from gbump.hdl.verilog import MODULE_NAME
    from gbump.testbench.gates.rtlil import elaborate

    return {label: elaborate(FragmentPipeline(EngineConfig(**changes)), top=MODULE_NAME).digest
            for label, changes in RTL_CONFIGS.items()}


def compute(parts=("render", "cycles", "rtl")) -> dict:
    cfg = EngineConfig()
    out = {}
    if "render" in parts:
        out["render"] = {}
        for name in BUILTIN_SCENES:
            out["render"].update(render_digests(name, cfg))
    if "cycles" in parts:
        out["cycles"] = cycle_digests(cfg)
    if "rtl" in parts:
        out["rtl"] = rtl_digests()
    return out


def load_reference() -> dict:
    return json.loads(REFERENCE.read_text())


def differences(expected: dict, got: dict, path: str = "") -> list[str]:
    """Readable lines naming every entry that differs (missing and extra ones too)."""
    if not isinstance(expected, dict) or not isinstance(got, dict):
        return [] if expected == got else [f"{path}: expected {expected!r}, got {got!r}"]
    lines = []
    for key in sorted(set(expected) | set(got)):
        where = f"{path}/{key}" if path else key
        if key not in got:
            lines.append(f"{where}: missing")
        elif key not in expected:
            lines.append(f"{where}: not in {REFERENCE.name}")
        else:
            lines += differences(expected[key], got[key], where)
    return lines


def _write(path: Path, data: dict):
    text = json.dumps(data, indent=1, sort_keys=True) + "\n"
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        json.loads(Path(tmp).read_text())
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", action="store_true", help=f"rewrite {REFERENCE.name} with this tree's digests")
    parser.add_argument("-o", "--output", type=Path, default=REFERENCE, help="where --update writes")
    args = parser.parse_args(argv)
    got = compute()
    if args.update:
        _write(args.output, got)
        print(f"wrote {args.output}")
        return 0
    lines = differences(load_reference(), got)
    print("\n".join(lines) if lines else f"all digests equal to {REFERENCE.name}")
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main())
