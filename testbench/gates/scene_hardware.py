"""The hardware one scene needs: the engine reduced to it, and what that saves in gates.

:func:`scene_hardware` renders the scene with the model (``fixed``, lights
culled per triangle), reduces the configuration to what the stream uses
(``gbump.model.skip.needs.scene_config``: light slots, blending units, palette
entries) and repacks the stream for it, so that the reduced RTL can be run
on exactly that scene. What a scene needs depends on what is visible, so it
is taken at one frame size. :func:`gate_comparison` synthesizes both engines
(``gbump.testbench.gates.estimate``, cached) for ``gbump verilog --for-scene``.
"""

from __future__ import annotations

from dataclasses import dataclass

from gbump.model.config import EngineConfig
from gbump.model.skip.needs import repack_stream, scene_config
from gbump.model.spec.records import FragmentStream
from gbump.model.pipeline.render import RenderResult, render_scene

__all__ = ["SceneHardware", "scene_hardware", "gate_comparison", "REDUCED_FIELDS"]

# The fields scene_config may change.
REDUCED_FIELDS = ("n_lights", "diffuse_unit", "specular_unit", "palette_index_bits", "unit_switch")


@dataclass
class SceneHardware:
    """``full`` and ``reduced`` configurations, the render at ``size`` and its stream
    repacked for the reduced engine (``stream``)."""

    full: EngineConfig
    reduced: EngineConfig
    size: tuple
    render: RenderResult
    stream: FragmentStream

    def changes(self) -> dict:
        """``{field: (full value, reduced value)}`` for every field that changed."""
        return {name: (getattr(self.full, name), getattr(self.reduced, name))
                for name in REDUCED_FIELDS if getattr(self.full, name) != getattr(self.reduced, name)}


def scene_hardware(scene, cfg: EngineConfig, size=(320, 240)) -> SceneHardware:
    """The engine ``scene`` needs at ``size``; its repacked stream renders the same image."""
    render = render_scene(scene, cfg, "fixed", size, skip=True)
    reduced = scene_config(cfg, render.stream)
    return SceneHardware(cfg, reduced, tuple(size), render, repack_stream(render.stream, reduced))


def gate_comparison(hardware: SceneHardware, jobs: int = 2) -> dict:
    """Gate equivalents and RAM bits of both engines (the headline ``flat`` flow)."""
    from gbump.testbench.gates.estimate import gate_report

    out = {}
    for name, cfg in (("reduced", hardware.reduced), ("full", hardware.full)):
        report = gate_report(cfg, flows=("flat",), jobs=jobs)
        out[name] = {"ge": report.total.ge, "ram_bits": report.total.ram_bits, "flip_flops": report.total.ff,
                     "cached": report.cached}
    out["ratio"] = out["reduced"]["ge"] / out["full"]["ge"] if out["full"]["ge"] else 0.0
    return out
