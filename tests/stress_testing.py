"""What the numerical stress tests share: scenes from OBJ text, and the checks every frame must pass.

:func:`check_frame` renders a scene with skipping on and off and in float,
runs the stream on the RTL (Verilator, one shared build per configuration)
and asserts, for that frame:

- skipping changes no bit, nor does shading only the visible fragments, and the RTL's image is the model's, bit for bit;
- every fragment the rasterizer emitted went into the pipeline and came out
  exactly once (one colour per fragment, one bump state per triangle, every
  fragment on the screen and at most once per pixel and triangle);
- nothing wrapped: every signal stays inside its documented width
  (``gbump.testbench.simulation.width_audit``) and every colour is a valid code;
- the error against ``float`` stays within the documented bound.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim_testing import CONFIGS, verilator
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.model.spec.frame_bounds import frame_error_bound
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.spec.records import check_stream
from gbump.model.pipeline.render import build_frame, render_frame
from gbump.model.pipeline.visible import render_visible
from gbump.model.scene.description import load_scene
from gbump.testbench.simulation.width_audit import audit_stream, overflows

SIZE = (32, 24)


def write_scene(folder: Path, name: str, text: str, obj: str | None = None):
    """A scene file (and its ``mesh.obj``) in ``folder``, loaded."""
    folder.mkdir(parents=True, exist_ok=True)
    if obj is not None:
        (folder / f"{name}.obj").write_text(obj)
        text = text.replace("{obj}", f"{name}.obj")
    path = folder / f"{name}.toml"
    path.write_text(text)
    return load_scene(path)


def obj_text(positions, uvs=None, normals=None, faces=None) -> str:
    """OBJ text of triangles ``faces`` (default: consecutive triples), 1-based as OBJ wants."""
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in positions]
    lines += [f"vt {u!r} {v!r}" for u, v in (uvs or [])]
    lines += [f"vn {x!r} {y!r} {z!r}" for x, y, z in (normals or [])]
    faces = faces or [(i, i + 1, i + 2) for i in range(0, len(positions) - 2, 3)]
    for face in faces:
        corners = []
        for i in face:
            corner = f"{i + 1}"
            if uvs or normals:
                corner += f"/{i + 1 if uvs else ''}"
            if normals:
                corner += f"/{i + 1}"
            corners.append(corner)
        lines.append("f " + " ".join(corners))
    return "\n".join(lines) + "\n"


def check_frame(scene, engine: str = "default", size=SIZE):
    """Every check of the module's docstring on one frame; returns (fixed render, frame)."""
    cfg = CONFIGS[engine]
    frame = build_frame(prepare_scene(scene, cfg), size=size)
    on = render_frame(frame, "fixed", skip=True)
    off = render_frame(frame, "fixed")
    floats = render_frame(frame, "float")
    assert np.array_equal(on.image, off.image), "skipping changed the image"
    assert np.array_equal(render_visible(frame.prepared, size, True).image, on.image), "shading the visible differs"
    for render in (on, off):
        stream = render.stream
        check_stream(stream)
        frags = stream.fragments
        assert len(frags) == len(frame.fragments.x) == render.stats["fragments"]
        assert np.all((frags["x"] >= 0) & (frags["x"] < size[0]) & (frags["y"] >= 0) & (frags["y"] < size[1]))
        key = (frags["triangle"].astype(np.int64) * size[1] + frags["y"]) * size[0] + frags["x"]
        assert len(np.unique(key)) == len(key), "a triangle emitted a pixel twice"
        assert np.array_equal(np.unique(frags["triangle"]), np.arange(len(stream.triangles)))
        expected = fragment_stage_fixed(stream)
        assert np.array_equal(expected, render.colors)
        assert expected.size == 0 or int(expected.max()) <= cfg.color_max
        result = verilator(engine).run(stream)
        c = result.counters
        assert c["fragments_in"] == c["colors_out"] == len(frags)
        assert c["states_in"] == len(stream.triangles)
        assert np.array_equal(result.colors, expected), "the RTL differs from the model"
        assert np.array_equal(render.recompose(result.colors), on.image)
        assert overflows(audit_stream(stream)) == []
    error = np.abs(on.image.astype(np.float64) - floats.image * cfg.color_max)
    bound = frame_error_bound(cfg, frame.prepared.scene, frame.stats["dda_max_steps"])
    assert error.size == 0 or error.max() <= bound
    return on, frame
