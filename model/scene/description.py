"""Scenes: camera, lights, objects with material and bump map; the TOML format.

``docs/scenes.md`` documents the format key by key. :func:`load_scene`
takes a built-in name (``BUILTIN_SCENES``) or a path, and every mistake in a
file raises :class:`SceneError` naming the file and the key.
"""

from __future__ import annotations

import math
from dataclasses import field
from pathlib import Path

import numpy as np

from gbump.model.scene.builtin import BUILTIN_SCENES
from gbump.model.scene.bumpmap import FILTERS
from gbump.model.errors import SceneError
from gbump.model.scene.heightfield import PATTERNS
from gbump.model.limits import MAX_MAP_SIDE, check_map, check_mesh
from gbump.model.scene.toml_reader import Table, too_short
from gbump.model.toml_cache import parse_toml
from gbump.model.values import value

__all__ = [
    "Camera", "DistantLight", "PointLight", "SpotLight", "Material", "BumpSpec", "MeshSpec",
    "SceneObject", "Scene", "load_scene", "parse_scene", "BUILTIN_SCENES", "MESH_KINDS", "UNIT_SETTINGS",
]

MESH_KINDS = ("sphere", "torus", "cylinder", "rectangle", "teapot", "obj")
# A material's setting of each blending unit (section 4.2; the engine's ``unit_switch`` carries it):
# on everywhere, off everywhere, or on only where the surface faces a bump light.
UNIT_SETTINGS = ("on", "off", "facing")


@value
class Camera:
    """A look-at camera; ``fov`` is the vertical field of view (perspective), ``height``
    the height of the view volume (orthographic)."""

    projection: str = "perspective"
    position: tuple = (0.0, -5.0, 0.0)
    target: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 0.0, 1.0)
    fov: float = 40.0
    height: float = 4.0
    near: float = 0.1
    far: float = 100.0


@value
class DistantLight:
    """A light at infinity; ``direction`` points towards the light.

    ``bump = True`` makes it a bump light (blended per fragment with
    factor ``k``); otherwise it feeds only the Gouraud colour.
    """

    direction: tuple
    color: tuple = (1.0, 1.0, 1.0)
    ambient: tuple = (0.0, 0.0, 0.0)
    bump: bool = True
    k: float = 1.0


@value
class PointLight:
    """A positional light of the Gouraud colour, OpenGL attenuation ``1/(c + l·d + q·d²)``."""

    position: tuple
    color: tuple = (1.0, 1.0, 1.0)
    ambient: tuple = (0.0, 0.0, 0.0)
    attenuation: tuple = (1.0, 0.0, 0.0)


@value
class SpotLight(PointLight):
    """A point light with an OpenGL cone: cut-off angle (degrees) and exponent."""

    direction: tuple = (0.0, 0.0, -1.0)
    cutoff: float = 30.0
    exponent: float = 0.0


@value
class Material:
    """An object's surface: OpenGL's colours and shininess, its colour texture, and where each
    blending unit adds to it (``UNIT_SETTINGS``)."""

    diffuse: tuple = (0.8, 0.8, 0.8)
    specular: tuple = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    ambient: tuple | None = None      # None: the diffuse colour, as glColorMaterial(AMBIENT_AND_DIFFUSE)
    emission: tuple = (0.0, 0.0, 0.0)
    texture: str | None = None        # an image file, "checker", or None (white)
    texture_repeat: tuple = (1.0, 1.0)
    texture_filter: str = "nearest"
    checks: int = 4
    diffuse_blend: str = "on"         # UNIT_SETTINGS: where the diffuse blending unit adds to the fragment
    specular_blend: str = "on"

    @property
    def switched(self) -> bool:
        """The material turns a blending unit off somewhere (needs an engine with ``unit_switch``)."""
        return (self.diffuse_blend, self.specular_blend) != ("on", "on")

    @property
    def ambient_color(self):
        return self.diffuse if self.ambient is None else self.ambient


@value
class BumpSpec:
    """An object's bump map: a height pattern (or an image file) of ``size`` texels with its
    ``params``, tiled ``repeat`` times over the texture coordinates and read with ``filter``."""

    pattern: str = "flat"
    size: tuple | None = (256, 256)   # (cols, rows) texels; None: an image pattern's own size
    repeat: tuple = (1.0, 1.0)
    filter: str = "nearest"
    file: str | None = None
    params: dict = field(default_factory=dict)


@value
class MeshSpec:
    """An object's mesh: a built-in kind (``MESH_KINDS``) with its ``params``, or an OBJ ``file``."""

    kind: str
    params: dict = field(default_factory=dict)
    file: str | None = None


@value
class SceneObject:
    """One object of a scene: its mesh, material and bump map, placed in the world by ``transform``."""

    mesh: MeshSpec
    material: Material
    bump: BumpSpec
    transform: np.ndarray             # 4×4 object-to-world
    cull: bool = True
    key: str = "object[0]"            # where it was defined, for messages


@value
class Scene:
    """A scene: its camera, lights and objects, the global ambient light and the background colour."""

    name: str
    source: str                       # file name or "built-in scene 'name'"
    base_dir: Path                    # where relative file names are resolved
    camera: Camera
    lights: tuple
    objects: tuple
    ambient: tuple = (0.2, 0.2, 0.2)  # OpenGL's global ambient light
    background: tuple = (0.0, 0.0, 0.0)

    @property
    def bump_lights(self):
        return [light for light in self.lights if isinstance(light, DistantLight) and light.bump]

    @property
    def gouraud_lights(self):
        return [light for light in self.lights if not (isinstance(light, DistantLight) and light.bump)]


# --- loading ------------------------------------------------------------------------------

def load_scene(name_or_path) -> Scene:
    """A built-in scene by name, or a scene file."""
    text = str(name_or_path)
    if text in BUILTIN_SCENES:
        return parse_scene(BUILTIN_SCENES[text], f"built-in scene '{text}'", Path("."), text)
    path = Path(text)
    if path.is_dir():
        raise SceneError(f"{path}: is a folder, not a scene file")
    if not path.is_file():
        raise SceneError(f"unknown scene '{text}': not a built-in ({', '.join(BUILTIN_SCENES)}) and no such file")
    try:
        source = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise SceneError(f"{path}: cannot read scene file: {e}") from None
    return parse_scene(source, str(path), path.parent, path.stem)


def parse_scene(text: str, source: str = "<string>", base_dir: Path = Path("."), name: str = "scene") -> Scene:
    root = Table(parse_toml(text, source, SceneError), source)
    top = root.table("scene", {})
    scene_name = top.string("name", name)
    ambient = top.color("ambient", (0.2, 0.2, 0.2))
    background = top.color("background", (0.0, 0.0, 0.0))
    top.done()
    camera = _camera(root.table("camera"))
    lights = tuple(_light(t) for t in root.tables("light"))
    objects = tuple(_object(t) for t in root.tables("object"))
    if not objects:
        raise SceneError(f"{source}: missing key 'object' (a scene needs at least one [[object]])")
    root.done()
    return Scene(scene_name, source, base_dir, camera, lights, objects, ambient, background)


def _camera(t: Table) -> Camera:
    projection = t.choice("projection", ("perspective", "orthographic"), "perspective")
    position = t.vector("position", 3)
    target = t.vector("target", 3, (0.0, 0.0, 0.0))
    up = t.vector("up", 3, (0.0, 0.0, 1.0), nonzero=True)
    fov = t.number("fov", 40.0, 0.0, 179.0, lo_open=True)
    height = t.number("height", 4.0, 0.0, lo_open=True)
    near = t.number("near", 0.1, 0.0, lo_open=True)
    far = t.number("far", 100.0, 0.0, lo_open=True)
    if far <= near:
        raise t.error("far", f"must be greater than near = {near:g}, not {far:g}")
    forward = np.subtract(target, position)
    if too_short(forward):
        raise t.error("target", f"must differ from the camera position: their difference {too_short(forward)}")
    if np.linalg.norm(np.cross(forward, up)) < 1e-9 * np.linalg.norm(forward) * np.linalg.norm(up):
        raise t.error("up", "must not be parallel to the viewing direction")
    t.done()
    return Camera(projection, position, target, up, fov, height, near, far)


def _light(t: Table):
    kind = t.choice("type", ("distant", "point", "spot"))
    color = t.color("color", (1.0, 1.0, 1.0))
    ambient = t.color("ambient", (0.0, 0.0, 0.0))
    if kind == "distant":
        direction = t.vector("direction", 3, nonzero=True)
        bump = t.boolean("bump", True)
        k = t.number("k", 1.0, 0.0, 1.0)
        t.done()
        return DistantLight(_unit(direction), color, ambient, bump, k)
    position = t.vector("position", 3)
    attenuation = t.vector("attenuation", 3, (1.0, 0.0, 0.0), 0.0, nonzero=True)
    if kind == "point":
        t.done()
        return PointLight(position, color, ambient, attenuation)
    direction = t.vector("direction", 3, nonzero=True)
    cutoff = t.number("cutoff", 30.0, 0.0, 90.0)
    exponent = t.number("exponent", 0.0, 0.0, 128.0)
    t.done()
    return SpotLight(position, color, ambient, attenuation, _unit(direction), cutoff, exponent)


def _unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return tuple(x / n for x in v)


def _object(t: Table) -> SceneObject:
    mesh = _mesh(t)
    material = _material(t.table("material", {}))
    bump = _bump(t.table("bump", {}))
    transform = _transform(t)
    cull = t.boolean("cull", True)
    t.done()
    return SceneObject(mesh, material, bump, transform, cull, t.path)


_MESH_KEYS = {
    "sphere": {"radius": 1.0, "segments": (32, 16)},
    "torus": {"major": 1.0, "minor": 0.4, "segments": (64, 32)},
    "cylinder": {"radius": 1.0, "height": 2.0, "segments": (32, 1)},
    "rectangle": {"width": 2.0, "height": 2.0, "segments": (1, 1)},
    "teapot": {"density": 8},
    "obj": {},
}


def _mesh(t: Table) -> MeshSpec:
    kind = t.choice("mesh", MESH_KINDS)
    params = {}
    for key, default in _MESH_KEYS[kind].items():
        if key == "segments":
            params[key] = t.vector(key, 2, default, 1, 4096, integer=True)
        elif key == "density":
            params[key] = t.integer(key, default, 1, 256)
        else:
            params[key] = t.number(key, default, 0.0, lo_open=True)
    if "segments" in params or "density" in params:
        key = "segments" if "segments" in params else "density"
        check_mesh(_triangles(kind, params), f"{t.source}: key '{t.key(key)}'")
    if kind == "torus" and params["minor"] >= params["major"]:
        raise t.error("minor", f"must be less than major = {params['major']:g}, not {params['minor']:g}")
    file = t.string("file") if kind == "obj" else None
    return MeshSpec(kind, params, file)


def _triangles(kind: str, params: dict) -> int:
    """How many triangles a built-in mesh of these parameters has (at most; caps included)."""
    if kind == "teapot":
        return 32 * 2 * params["density"] ** 2
    nu, nv = params["segments"]
    return 2 * nu * (nv + 1)


def _material(t: Table) -> Material:
    diffuse = t.color("diffuse", (0.8, 0.8, 0.8))
    specular = t.color("specular", (0.0, 0.0, 0.0))
    shininess = t.number("shininess", 0.0, 0.0, 1024.0)
    ambient = t.color("ambient", None)
    emission = t.color("emission", (0.0, 0.0, 0.0))
    texture = t.string("texture", None)
    repeat = t.vector("texture_repeat", 2, (1.0, 1.0), 0.0, nonzero=True)
    if min(repeat) <= 0:
        raise t.error("texture_repeat", f"must be two numbers greater than 0, not {list(repeat)}")
    tex_filter = t.choice("texture_filter", FILTERS, "nearest")
    checks = t.integer("checks", 4, 1, 1024)
    diffuse_blend = t.choice("diffuse_blend", UNIT_SETTINGS, "on")
    specular_blend = t.choice("specular_blend", UNIT_SETTINGS, "on")
    t.done()
    return Material(diffuse, specular, shininess, ambient, emission, texture, repeat, tex_filter, checks,
                    diffuse_blend, specular_blend)


_PATTERN_KEYS = {
    "flat": {},
    "sphere-caps": {"caps": (4, 1, 256), "radius": (0.5, 0.0, 0.5), "depth": (1.0, 0.0, 100.0)},
    "bricks": {"courses": (4, 1, 256), "columns": (2, 1, 256), "mortar": (0.1, 0.0, 0.9),
               "bevel": (0.1, 0.0, 0.5), "depth": (0.05, 0.0, 100.0)},
    "mexican-hat": {"sigma": (0.15, 0.0, 10.0), "depth": (0.1, 0.0, 100.0)},
    "cylinder": {"angle_deg": (30.0, 0.0, 179.0)},
    "image": {"depth": (1.0, 0.0, 100.0)},
}


def _bump(t: Table) -> BumpSpec:
    pattern = t.choice("pattern", PATTERNS, "flat")
    # An image's own size, unless size asks for another (the image is then resampled).
    size = t.vector("size", 2, None if pattern == "image" else (256, 256), 1, MAX_MAP_SIDE, integer=True)
    if size is not None:
        check_map(*size, f"{t.source}: key '{t.key('size')}'")
    repeat = t.vector("repeat", 2, (1.0, 1.0), 0.0, nonzero=True)
    if min(repeat) <= 0:
        raise t.error("repeat", f"must be two numbers greater than 0, not {list(repeat)}")
    bump_filter = t.choice("filter", FILTERS, "nearest")
    params = {}
    for key, (default, lo, hi) in _PATTERN_KEYS[pattern].items():
        if isinstance(default, int):
            params[key] = t.integer(key, default, lo, hi)
        else:
            params[key] = t.number(key, default, lo, hi, lo_open=(key in ("sigma", "angle_deg")))
    file = t.string("file") if pattern == "image" else None
    t.done()
    return BumpSpec(pattern, size, repeat, bump_filter, file, params)


def _transform(t: Table) -> np.ndarray:
    translate = t.vector("translate", 3, (0.0, 0.0, 0.0))
    rotate = t.vector("rotate", 3, (0.0, 0.0, 0.0))
    scale_value = t.data.get("scale", 1.0)
    if isinstance(scale_value, list):
        scale = t.vector("scale", 3)
    else:
        scale = (t.number("scale", 1.0),) * 3
    if any(s == 0 for s in scale):
        raise t.error("scale", f"must not be zero, not {t.data['scale']!r}")
    rx, ry, rz = np.radians(rotate)
    m = np.diag([*scale, 1.0])
    for axis, angle in ((0, rx), (1, ry), (2, rz)):
        m = _rotation(axis, angle) @ m
    m[:3, 3] = translate
    return m


def _rotation(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(4)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r
