"""The paper's Figures 2 to 9, rendered by the fixed-point engine beside their ``ideal`` references,
and Figure 10, the per-fragment switch-off of section 4.2 (which the paper describes without a figure).

A figure is one or more :class:`Panel`: a scene (a built-in one, perhaps
changed), the engine configuration that draws it, and the reference it is
measured against — the ``ideal`` rendering (per-pixel Phong with Blinn bump
mapping) of the image the figure means to show. Usually that is the
panel's own scene; where a panel shows a failure (the classic pipeline
order, unfiltered or flat maps), the reference stays the intended image, so
that the error image *is* the failure.

:func:`render_panel` gives the two images, the error metrics
(``metrics.compare_images``) and two measures of the figures' claims:

- ``black_texel_lsb``: the mean colour of the fragments on black texels,
  which only a highlight can light (Figures 2 and 3);
- ``flat_triangles``: of the triangles that the reference shades with a
  gradient (more than ``FLAT_REFERENCE_LSB`` across their visible
  fragments, of which there are at least ``FLAT_MIN_FRAGMENTS``), the share
  that the engine gives one colour: the flat-shading artifact (Figures 7
  and 8).
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from importlib.resources import files
from typing import Callable

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.metrics import compare_images, error_image
from gbump.model.pipeline.prepare import prepare_scene
from gbump.model.pipeline.render import RenderResult, build_frame, render_frame
from gbump.model.skip.frame import light_cycles
from gbump.model.scene.description import BUILTIN_SCENES, BumpSpec, Scene, load_scene, parse_scene
from gbump.model.values import value

__all__ = ["Panel", "Figure", "FIGURES", "PanelResult", "render_panel", "select_figures", "claims", "FLAT_MIN_FRAGMENTS",
           "FLAT_REFERENCE_LSB"]

FIGURE_SCENES = files("gbump.model.gallery") / "data"
FLAT_MIN_FRAGMENTS = 8
FLAT_REFERENCE_LSB = 2.0


@value
class Panel:
    """One image of a figure.

    Attributes
    ----------
    key : str
        Short name, used for file names (``"7b"``).
    title : str
    scene : str
        A built-in scene or a figure scene (``model/gallery/data/``), by name.
    config : dict
        ``EngineConfig`` fields that differ from the base configuration.
    variant : callable or None
        ``Scene -> Scene``: what the engine draws instead of ``scene``
        (the reference is always of ``scene`` itself).
    reference_config : dict or None
        The reference's configuration changes; None: the same as ``config``.
    """

    key: str
    title: str
    scene: str
    config: dict = field(default_factory=dict)
    variant: Callable | None = None
    reference_config: dict | None = None


@value
class Figure:
    """One of the paper's figures: its number, caption, what to look for, and its panels."""

    number: int
    caption: str
    shows: str
    panels: tuple


def _scene(name: str) -> Scene:
    """A built-in scene, or one of the figures' own scenes (``model/gallery/data/NAME.toml``)."""
    if name in BUILTIN_SCENES:
        return load_scene(name)
    return parse_scene((FIGURE_SCENES / f"{name}.toml").read_text(), f"figure scene '{name}'", name=name)


def _with_bump(scene: Scene, **changes) -> Scene:
    objects = tuple(dataclasses.replace(obj, bump=dataclasses.replace(obj.bump, **changes)) for obj in scene.objects)
    return dataclasses.replace(scene, objects=objects)


def nearest_filter(scene: Scene) -> Scene:
    """Every bump map sampled nearest (Figure 5A's unfiltered panel)."""
    return _with_bump(scene, filter="nearest")


def flat_map(scene: Scene) -> Scene:
    """Every bump map flat (Figure 8's facets)."""
    objects = tuple(dataclasses.replace(obj, bump=BumpSpec()) for obj in scene.objects)
    return dataclasses.replace(scene, objects=objects)


def bump_lights_in_gouraud(scene: Scene) -> Scene:
    """Each bump light also lights the Gouraud colour (as a non-bump twin, without ambient):
    what the unperturbed-normal skip leaves a fragment to."""
    twins = tuple(dataclasses.replace(light, bump=False, ambient=(0.0, 0.0, 0.0)) for light in scene.bump_lights)
    return dataclasses.replace(scene, lights=scene.lights + twins)


def units_on(scene: Scene) -> Scene:
    """Every material's blending units on everywhere (Figure 10 without the switch-off)."""
    objects = tuple(dataclasses.replace(obj, material=dataclasses.replace(obj.material, diffuse_blend="on",
                                                                          specular_blend="on"))
                    for obj in scene.objects)
    return dataclasses.replace(scene, objects=objects)


def small_cylinder_map(scene: Scene) -> Scene:
    """Figure 5B: the smooth cylinder from a map of 16 x 1 texels, repeated once per facet."""
    return _with_bump(scene, size=(16, 1))


FIGURES = (
    Figure(2, "Diffuse and specular Gouraud bump blending, DiffuseBlend–Texture–SpecularBlend order",
           "the highlights stay on the black texels of the checker texture",
           (Panel("2", "the paper's order", "checker-highlights"),)),
    Figure(3, "The same with the classic Texture–Diffuse/SpecularBlend order",
           "the texture multiplies the highlight away on black texels; the reference is the paper's order, "
           "so the error image is the lost highlights",
           (Panel("3", "classic order", "checker-highlights", {"pipeline_order": "texture-blend"},
                  reference_config={}),)),
    Figure(4, "Torus with a sphere-cap bump map, two lights: white from the right, purple from the left",
           "two coloured highlights on every cap", (Panel("4", "torus", "torus-spheres"),)),
    Figure(5, "Natural surface simulation",
           "A: filtered bump vectors shade smoothly across a small map's texels, unfiltered ones shade each "
           "texel flat; B: a 16 x 1 map repeated per facet makes a 12-sided cylinder smooth",
           (Panel("5a", "A: filtered bump vectors (bilinear, direct normals)", "natural-surface",
                  {"normal_source": "direct"}),
            Panel("5a-nearest", "A, unfiltered (nearest, palette) against the filtered reference", "natural-surface",
                  variant=nearest_filter, reference_config={"normal_source": "direct"}),
            Panel("5b", "B: a small repeated cylinder map (16 x 1 texels)", "cylinder-smooth",
                  variant=small_cylinder_map))),
    Figure(6, "Sphere with a brick bump map: white light on the bumps, red and green spot lights via the "
              "Gouraud colour",
           "bricks lit by the white light; the spot lights' colour, smooth, from the Gouraud colour",
           (Panel("6", "sphere", "sphere-bricks"),)),
    Figure(7, "Flat-shading artifact with constant bump normals on a curved surface",
           "A: constant L and H per triangle and the unperturbed normal shade every triangle flat; "
           "B: the unperturbed-normal skip leaves those fragments to the Gouraud colour, which the bump "
           "light then also lights; C: interpolated L and H (the paper's future work)",
           (Panel("7a", "A: the artifact", "flat-artifact"),
            Panel("7b", "B: cured by the unperturbed-normal skip", "flat-artifact", {"skip_unperturbed": True},
                  variant=bump_lights_in_gouraud),
            Panel("7c", "C: cured by interpolated L and H", "flat-artifact",
                  {"half_vector": "interpolated", "light_vector": "interpolated"}))),
    Figure(8, "Simulated smooth shading with Gouraud bump mapping",
           "A: the 12-sided cylinder's own surface normals, baked into its bump map, shade it smooth; "
           "B: the flat map on the same cylinder shows its facets",
           (Panel("8", "A: baked cylinder map", "cylinder-smooth"),
            Panel("8-flat", "B: flat map, against the same reference", "cylinder-smooth", variant=flat_map))),
    Figure(9, "Teapot with a \"mexican hat\" bump map", "the bump on every patch",
           (Panel("9", "teapot", "teapot-mexican-hat"),)),
    Figure(10, "Section 4.2: both blending units switched off per fragment (no figure in the paper)",
           "A: two bump lights from behind light the caps on the side the sphere itself shadows (B·L and B·H "
           "of a tilted cap normal are positive past the terminator; specular is never gated by B·L > 0); "
           "B: the colour fragment switches both units off where the surface faces away from both lights, "
           "which leaves the Gouraud colour there and costs those fragments one light cycle instead of two",
           (Panel("10a", "A: units on everywhere, against the switched-off reference", "backlit-bumps",
                  {"unit_switch": True}, variant=units_on),
            Panel("10b", "B: units off where the surface faces away from every bump light", "backlit-bumps",
                  {"unit_switch": True}))),
)


def select_figures(numbers=None) -> tuple:
    """The figures with these numbers (all when None); an unknown number is a :class:`GbumpError`."""
    if numbers is None:
        return FIGURES
    known = {f.number: f for f in FIGURES}
    unknown = [n for n in numbers if n not in known]
    if unknown:
        raise GbumpError(f"no figure {unknown[0]}: the figures are {', '.join(str(n) for n in known)}")
    return tuple(known[n] for n in sorted(set(numbers)))


@value(frozen=False)
class PanelResult:
    """A rendered panel: the engine's image (codes), the reference (float), the error image and the numbers."""

    panel: Panel
    engine: RenderResult
    reference: RenderResult
    error: np.ndarray
    metrics: dict


def render_panel(panel: Panel, base: EngineConfig, size) -> PanelResult:
    """Render ``panel`` at ``size`` (w, h) with ``base`` plus the panel's changes, and its reference."""
    scene = _scene(panel.scene)
    cfg = base.replace(**panel.config)
    drawn = panel.variant(scene) if panel.variant else scene
    frame = build_frame(prepare_scene(drawn, cfg), size=size)
    engine = render_frame(frame, "fixed")
    ref_cfg = cfg if panel.reference_config is None else base.replace(**panel.reference_config)
    if drawn is scene and ref_cfg == cfg:
        reference = render_frame(frame, "ideal")
    else:
        reference = render_frame(build_frame(prepare_scene(scene, ref_cfg), size=size), "ideal")
    metrics = compare_images(engine.image, reference.image, engine.color_max, None, engine.covered())
    metrics.update(claims(engine, reference))
    error = error_image(engine.image, reference.image, engine.color_max, None)
    return PanelResult(panel, engine, reference, error, metrics)


def claims(engine: RenderResult, reference: RenderResult) -> dict:
    """The measures of the module's docstring, from the fixed rendering's stream and both images."""
    frags = engine.stream.fragments
    scale = 255 / engine.color_max
    black = np.all(frags["texel"] == 0, axis=1)
    out = {"black_texel_fragments": int(np.count_nonzero(black)),
           "black_texel_lsb": float(engine.colors[black].mean() * scale) if black.any() else 0.0,
           "light_cycles": light_cycles(engine.stream)}
    x, y = (np.asarray(v, dtype=np.int64) for v in engine.xy)
    width, height = engine.size
    pix = y * width + x
    last = np.full(width * height, -1, dtype=np.int64)
    np.maximum.at(last, pix, np.arange(len(pix)))
    seen = np.flatnonzero(last[pix] == np.arange(len(pix)))
    tri = frags["triangle"][seen]
    out["flat_triangles"] = 0.0
    if len(tri):
        starts = np.flatnonzero(np.concatenate([[True], tri[1:] != tri[:-1]]))
        counts = np.diff(np.append(starts, len(tri)))
        mine = engine.colors[seen].astype(np.int64)
        ideal = reference.image[y[seen], x[seen]] * 255

        def spread(values):
            return (np.maximum.reduceat(values, starts) - np.minimum.reduceat(values, starts)).max(axis=1)

        shaded = (counts >= FLAT_MIN_FRAGMENTS) & (spread(ideal) > FLAT_REFERENCE_LSB)
        if shaded.any():
            out["flat_triangles"] = float(np.mean(spread(mine)[shaded] == 0))
    return out
