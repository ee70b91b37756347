"""Co-simulation: the model's frame and the RTL's frame from the same fragment stream.

:func:`cosim_stream` runs one stream on an engine and compares the colours
fragment by fragment; :func:`cosim_scene` renders a scene with the model
(``fixed`` mode), runs the render's exact stream on the RTL, rebuilds the
frame with the RTL's colours and compares the two frame buffers pixel by
pixel. Both return a :class:`CosimReport` with the mismatches (first ones in
full: pixel, triangle, fragment inputs, expected and got), cycles, times and
coverage; a scene's report also compares the two frames as every comparison
does (``gbump.model.metrics``: whole frame, and ``covered`` over the pixels
some fragment reached).
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.records import FragmentStream

from gbump.testbench.simulation.model_stream import model_render
from gbump.testbench.simulation.protocol import EngineResult
from gbump.testbench.simulation.stalls import StallPattern

# What is needed only once the RTL runs (the model's fragment stage, the coverage bins,
# the metrics) is imported then, while it runs, not before it starts.

__all__ = ["ENGINES", "make_engine", "CosimReport", "cosim_stream", "cosim_scene", "compare_frames", "FrameComparison",
           "MISMATCHES_SHOWN"]

ENGINES = ("verilator", "pysim", "icarus", "cocotb-verilator")
MISMATCHES_SHOWN = 10


def make_engine(name: str, cfg: EngineConfig):
    """An engine object with ``run(stream, stall_seed, stall_prob, *, stalls) -> EngineResult``."""
    if name == "verilator":
        from gbump.testbench.simulation.verilator.engine import VerilatorEngine
        return VerilatorEngine(cfg)
    if name == "pysim":
        from gbump.testbench.simulation.pysim import PysimEngine
        return PysimEngine(cfg)
    if name in ("icarus", "cocotb-verilator"):
        from gbump.testbench.cocotb.engine import CocotbEngine
        return CocotbEngine(cfg, name)
    raise ValueError(f"engine must be one of {', '.join(ENGINES)}, not {name!r}")


@dataclass
class CosimReport:
    """The outcome of one co-simulation.

    Attributes
    ----------
    engine : str
    fragments : int
    mismatch_count : int
        Differing pixels (scenes) or fragments (bare streams).
    mismatches : list of dict
        The first :data:`MISMATCHES_SHOWN`, each with pixel, fragment, triangle,
        the fragment's inputs, expected and got.
    result : EngineResult
    coverage : dict
    seconds : dict
        ``render`` (model), ``engine`` (RTL run), ``build`` (0 when cached).
    images : dict
        ``model`` and ``rtl`` frame buffers (scenes only).
    skip : dict or None
        What the model's render skipped (scenes only; ``gbump.model.skip.frame``).
    model_cached : bool
        The model's render came from the cache (``gbump.testbench.simulation.model_stream``).
    compare : dict or None
        The RTL's frame against the model's (scenes only): ``compare_images`` figures,
        whole frame and ``covered``.
    """

    engine: str
    fragments: int
    mismatch_count: int
    mismatches: list
    result: EngineResult
    coverage: dict
    seconds: dict
    images: dict = field(default_factory=dict)
    skip: dict | None = None
    model_cached: bool = False
    compare: dict | None = None

    @property
    def equal(self) -> bool:
        return self.mismatch_count == 0

    @property
    def light_cycles(self) -> int:
        """Fragment-light cycles: one per enabled light of each fragment, one for a fragment with none."""
        used = [self.coverage[name] for name in self.coverage if name.startswith("lights_used_")]
        return int(used[0] + sum(k * count for k, count in enumerate(used)))

    def as_json(self) -> dict:
        from gbump.model.metrics import json_ready

        cycles = self.result.cycles
        return {
            "engine": self.engine,
            "equal": self.equal,
            "fragments": self.fragments,
            "mismatch_count": self.mismatch_count,
            "mismatches": self.mismatches,
            "cycles": cycles,
            "cycles_per_fragment": cycles / self.fragments if self.fragments else 0.0,
            "light_cycles": self.light_cycles,
            "seconds": self.seconds,
            "model_cached": self.model_cached,
            "head_start": self.result.head_start,
            "counters": self.result.counters,
            "coverage": self.coverage,
            **({"skip": self.skip} if self.skip is not None else {}),
            **({"compare": {"against": "model", **json_ready(self.compare)}} if self.compare is not None else {}),
        }


def _fragment_inputs(stream: FragmentStream, i: int) -> dict:
    frag = stream.fragments[i]
    tri = stream.triangles[frag["triangle"]]
    inputs = {"gouraud": frag["gouraud"].tolist(), "texel": frag["texel"].tolist(),
              "enable": int(tri["enable"])}
    if stream.cfg.normal_source == "palette":
        inputs.update(index=int(frag["index"]), palette=int(tri["palette"]),
                      normal=stream.palettes[int(tri["palette"]), int(frag["index"])].tolist())
    else:
        inputs["normal"] = frag["normal"].tolist()
    if stream.cfg.specular_unit:
        inputs["power_table"] = int(tri["power_table"])
    return inputs


def _mismatch(stream, i, expected, got) -> dict:
    frag = stream.fragments[i]
    return {"pixel": [int(frag["x"]), int(frag["y"])], "fragment": int(i), "triangle": int(frag["triangle"]),
            "inputs": _fragment_inputs(stream, i), "expected": [int(v) for v in expected],
            "got": [int(v) for v in got]}


def cosim_stream(engine, stream: FragmentStream, stalls: StallPattern | None = None) -> CosimReport:
    """Run ``stream`` on ``engine`` and compare each fragment's colour with the model's."""
    from gbump.model.spec.fragment import fragment_stage_fixed
    from gbump.testbench.simulation.coverage import measure_coverage

    stats = {}
    expected = fragment_stage_fixed(stream, stats)
    result = engine.run(stream, stalls=stalls or StallPattern())
    coverage = measure_coverage(stream.cfg, stats, result)
    bad = np.flatnonzero(np.any(result.colors != expected, axis=1))
    shown = [_mismatch(stream, i, expected[i], result.colors[i]) for i in bad[:MISMATCHES_SHOWN]]
    return CosimReport(engine.name, len(stream.fragments), len(bad), shown, result, coverage,
                       {"render": 0.0, "engine": result.seconds, "build": result.build_seconds})


def cosim_scene(scene, cfg: EngineConfig, size, engine, stalls: StallPattern | None = None,
                skip: bool = False) -> CosimReport:
    """Render ``scene`` with the model, run its stream on ``engine``, compare the frame buffers.

    ``skip``: the model culls the bump lights each triangle cannot use (the RTL
    then spends no cycle on them) and takes its shortcuts; ``skip`` in the
    report says what was skipped.
    """
    with ThreadPoolExecutor(1, thread_name_prefix="gbump-engine") as simulator:
        running = []
        # The engine runs the stream while the model computes its colours (the ctypes call of
        # the Verilator engine releases the GIL): the wall time is the longer of the two.
        start = time.perf_counter()
        render, cached = model_render(scene, cfg, size, skip, lambda stream: running.append(
            _begin(engine, simulator, stream, stalls or StallPattern())))
        render_seconds = time.perf_counter() - start
        from gbump.testbench.simulation.coverage import measure_coverage

        covered = render.covered()   # while the RTL runs
        result = running[0].result()
    # The render's event counts are those of the fragment stage on this very stream.
    coverage = measure_coverage(cfg, render.stats["stage"], result)
    frame = compare_frames(render, result.colors, covered=covered)
    return CosimReport(engine.name, len(render.stream.fragments), frame.mismatch_count, frame.mismatches, result,
                       coverage, {"render": render_seconds, "engine": result.seconds, "build": result.build_seconds},
                       {"model": render.image, "rtl": frame.image, "color_max": render.color_max},
                       render.stats.get("skip"), cached, frame.compare)


@dataclass(frozen=True)
class FrameComparison:
    """The RTL's frame against the model's: the frame, the differing pixels, the first ones
    in full, and the ``compare_images`` figures."""

    image: np.ndarray
    mismatch_count: int
    mismatches: list
    compare: dict


def compare_frames(render, colors, shortcut: bool = True, covered=None) -> FrameComparison:
    """The frame the RTL's per-fragment ``colors`` make, compared with the model's ``render``
    (``covered``: its ``render.covered()``, if already made).

    ``shortcut``: when the RTL's colours are the model's, its frame is the model's (both
    are the same composition of the same colours), so nothing is composed or searched;
    the figures are the same either way (the tests run both ways).
    """
    from gbump.model.metrics import compare_images

    if shortcut and colors.dtype == render.colors.dtype and np.array_equal(colors, render.colors):
        rtl_image, xs, ys = render.image, (), ()
    else:
        rtl_image = render.recompose(colors)
        ys, xs = np.nonzero(np.any(rtl_image != render.image, axis=2))
    stream = render.stream
    shown = []
    if len(xs):
        # The fragment that wrote a pixel last is the one the frame buffer shows.
        width = render.size[0]
        pix = stream.fragments["y"].astype(np.int64) * width + stream.fragments["x"]
        last_of = dict(zip(*_last_writers(pix)))
        for x, y in zip(xs[:MISMATCHES_SHOWN], ys[:MISMATCHES_SHOWN]):
            i = last_of[int(y) * width + int(x)]
            shown.append(_mismatch(stream, i, render.image[y, x], rtl_image[y, x]))
    covered = render.covered() if covered is None else covered
    compare = compare_images(rtl_image, render.image, render.color_max, render.color_max, covered)
    return FrameComparison(rtl_image, int(len(xs)), shown, compare)


def _begin(engine, simulator, stream, stalls):
    """``engine``'s run of ``stream`` under way, its ``result()`` to come. An engine that starts
    a run itself (the Verilator engine's ``begin``) has the RTL running when this returns, before
    the caller's next work takes the GIL; any other runs on ``simulator``."""
    begin = getattr(engine, "begin", None)
    return begin(stream, stalls=stalls) if begin else simulator.submit(engine.run, stream, stalls=stalls)


def _last_writers(pix):
    """(pixels, fragment index of the last fragment on each)."""
    unique, first = np.unique(pix[::-1], return_index=True)
    return unique.tolist(), (len(pix) - 1 - first).tolist()
