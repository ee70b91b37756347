"""Scene assets, built once per scene and configuration: meshes in world space,
bump maps, textures and (palette mode) the bump palette.

These are what a driver prepares before drawing frames (like uploading
textures and building mipmaps), so the benchmark times them apart from the
frame. Errors that depend on the configuration are raised here, naming the
scene file and key.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from gbump.model import cache
from gbump.model.compiled import platform_libc, processor
from gbump.model.values import holder
from gbump.model.pipeline import geometry
from gbump.model.scene import bumpmap, heightfield
from gbump.model.scene.bumpmap import BumpMap, Map2D, make_bump_map, make_texture
from gbump.model.config import EngineConfig
from gbump.model.errors import SceneError
from gbump.model.pipeline.geometry import SceneGeometry, bump_frames, vertex_tangents
from gbump.model.pipeline.unit_switch import check_switches, vertex_switches
from gbump.model.scene.mesh import Mesh, cylinder, rectangle, sphere, teapot, torus
from gbump.model.spec import palette as palette_module
from gbump.model.spec.palette import Palette, build_palette
from gbump.model.scene.description import Scene

__all__ = ["PreparedScene", "prepare_scene", "object_mesh"]

_PALETTES: dict[str, Palette] = {}
# Bump maps and palettes on disk, keyed by what makes them and the code that does.
_ASSETS = cache.DiskCache("assets", 512 << 20)
_MAP_CODE = b"".join(Path(m.__file__).read_bytes() for m in (bumpmap, heightfield))
_PALETTE_CODE = Path(palette_module.__file__).read_bytes()
# The scene's geometry with its triangles' bump frames and its vertices' tangents: the code that makes
# and checks the meshes (this module's object_mesh, the mesh kinds, the OBJ reader and what it checks
# with, the teapot's patches) and the geometry stage's; NumPy, whose BLAS transforms the vertices, and
# the C library, whose functions its sines and cosines may call; and, in the key, the processor, by
# which both pick their code.
_MODEL_FOLDER = Path(__file__).parents[1]
_GEOMETRY_CODE = (np.__version__.encode(), platform_libc().encode(),
                  *((_MODEL_FOLDER / name).read_bytes()
                    for name in ("pipeline/prepare.py", "pipeline/geometry.py", "scene/mesh.py", "scene/obj.py",
                                 "scene/teapot.py", "scene/data/teapot.txt", "scene/toml_reader.py", "files.py")))
_GEOMETRY_NAMES = ("positions", "normals", "uvs", "triangles", "vertex_object", "triangle_object")
_FRAME_NAMES = ("t", "b", "n", "zero_area", "degenerate_uv")
_TANGENT_NAMES = ("tu", "tv")


@holder
class PreparedScene:
    """Attributes: ``scene``, ``cfg``, ``geometry`` (SceneGeometry), ``frames`` (per-triangle
    T, B, N, zero_area, degenerate_uv), ``tangents`` (per-vertex u and v directions),
    ``bump_maps`` and ``textures`` (per object); in palette mode ``palettes`` (one
    per distinct bump map), ``palette_of`` (each object's palette) and
    ``palette_indices`` (each object's map as flat palette indices); ``unit_off``, per
    blending unit, which vertices switch it off (``model/pipeline/unit_switch.py``)."""

    scene: Scene
    cfg: EngineConfig
    geometry: SceneGeometry
    frames: tuple
    tangents: tuple
    bump_maps: list[BumpMap]
    textures: list[Map2D | None]
    palettes: list[Palette] | None
    palette_of: list[int] | None
    palette_indices: list[np.ndarray] | None
    unit_off: dict | None = None


def object_mesh(obj, scene: Scene) -> Mesh:
    spec, where = obj.mesh, f"{scene.source}: key '{obj.key}'"
    p = spec.params
    segments = f"{scene.source}: key '{obj.key}.segments'"
    if spec.kind == "obj":
        from gbump.model.scene.obj import read_obj   # here: only a scene with a mesh file reads one

        mesh = read_obj(scene.base_dir / spec.file)
    elif spec.kind == "teapot":
        mesh = teapot(p["density"], f"{scene.source}: key '{obj.key}.density'")
    else:
        maker = {"sphere": lambda: sphere(p["radius"], *p["segments"], where=segments),
                 "torus": lambda: torus(p["major"], p["minor"], *p["segments"], where=segments),
                 "cylinder": lambda: cylinder(p["radius"], p["height"], *p["segments"], where=segments),
                 "rectangle": lambda: rectangle(p["width"], p["height"], *p["segments"], where=segments)}
        mesh = maker[spec.kind]()
    return mesh.transformed(obj.transform).check(where)


def _check(scene: Scene, cfg: EngineConfig):
    check_switches(scene, cfg)
    bump = scene.bump_lights
    if len(bump) > cfg.n_lights:
        raise SceneError(f"{scene.source}: key 'light': {len(bump)} bump lights (distant, bump = true), "
                         f"but the engine has {cfg.n_lights} light slots (n_lights)")
    if cfg.normal_source == "palette":
        for obj in scene.objects:
            if obj.bump.filter != "nearest":
                raise SceneError(f"{scene.source}: key '{obj.key}.bump.filter': palette mode "
                                 f"(normal_source = 'palette') takes nearest filtering only, not {obj.bump.filter!r}")


def prepare_scene(scene: Scene, cfg: EngineConfig) -> PreparedScene:
    _check(scene, cfg)
    geo, frames, tangents = _geometry(scene)
    where = [f"{scene.source}: {obj.key}" for obj in scene.objects]
    made = [_bump_map(obj.bump, scene.base_dir, w + ".bump") for obj, w in zip(scene.objects, where)]
    maps = [bump for bump, _ in made]
    textures = [make_texture(obj.material, scene.base_dir, w + ".material") for obj, w in zip(scene.objects, where)]
    palettes = palette_of = indices = None
    if cfg.normal_source == "palette":
        keys = [f"{content}/{bump.values.shape}/{cfg.palette_index_bits}/{cfg.normal_bits}" for bump, content in made]
        distinct = list(dict.fromkeys(keys))
        palettes = [_palette(cfg, key, maps[keys.index(key)]) for key in distinct]
        palette_of = [distinct.index(key) for key in keys]
        indices = [palettes[p].indices.reshape(-1) for p in palette_of]
    unit_off = vertex_switches(scene, geo) if cfg.unit_switch else None
    return PreparedScene(scene, cfg, geo, frames, tangents, maps, textures, palettes, palette_of, indices, unit_off)


def _geometry(scene: Scene) -> tuple[SceneGeometry, tuple, tuple]:
    """The objects' meshes in world space as one :class:`SceneGeometry`, its triangles'
    ``bump_frames`` and its vertices' ``vertex_tangents``, kept on disk by what makes them: each
    object's mesh description, transform and mesh file, and :data:`_GEOMETRY_CODE`. (Making the
    meshes, and hashing them to find their frames, took most of a preparation.)"""
    objects = scene.objects
    sources = _mesh_files(scene)
    if sources is not None:
        described = (part for obj, source in zip(objects, sources) for part in (repr(obj.mesh), obj.transform, source))
        key = cache.digest(*described, *_GEOMETRY_CODE, processor())
        entry = _ASSETS.load(key)
        if entry is not None and set(entry) == {*_GEOMETRY_NAMES, *_FRAME_NAMES, *_TANGENT_NAMES}:
            geo = SceneGeometry(*(entry[name] for name in _GEOMETRY_NAMES), objects=list(objects))
            return geo, tuple(entry[name] for name in _FRAME_NAMES), tuple(entry[name] for name in _TANGENT_NAMES)
    meshes = [object_mesh(obj, scene) for obj in objects]
    offsets = np.cumsum([0] + [len(m.positions) for m in meshes])
    geo = SceneGeometry(
        positions=np.concatenate([m.positions for m in meshes]),
        normals=np.concatenate([m.normals for m in meshes]),
        uvs=np.concatenate([m.uvs for m in meshes]),
        triangles=np.concatenate([m.triangles + o for m, o in zip(meshes, offsets)]).astype(np.int64),
        vertex_object=np.repeat(np.arange(len(meshes)), [len(m.positions) for m in meshes]),
        triangle_object=np.repeat(np.arange(len(meshes)), [len(m.triangles) for m in meshes]),
        objects=list(objects),
    )
    frames = bump_frames(geo.positions, geo.uvs, geo.triangles)
    tangents = vertex_tangents(geo.positions, geo.triangles, frames)
    if sources is not None and _mesh_files(scene) == sources:   # (a file changed meanwhile: its key is not this)
        arrays = [getattr(geo, name) for name in _GEOMETRY_NAMES] + list(frames + tangents)
        _ASSETS.store(key, dict(zip(_GEOMETRY_NAMES + _FRAME_NAMES + _TANGENT_NAMES, arrays)))
    return geo, frames, tangents


def _content(bump: BumpMap) -> str:
    """The digest of a map's normals, by which palettes are kept: one per distinct map."""
    return hashlib.sha256(bump.values.tobytes()).hexdigest()


def _mesh_files(scene: Scene) -> list[bytes] | None:
    """The bytes of each object's mesh file (empty for a built-in kind), or None if one cannot be
    read (the geometry is then made and not kept: ``read_obj`` names what is wrong with the file)."""
    try:
        return [(scene.base_dir / obj.mesh.file).read_bytes() if obj.mesh.kind == "obj" else b""
                for obj in scene.objects]
    except OSError:
        return None


def _bump_map(spec, base_dir, where) -> tuple[BumpMap, str]:
    """``make_bump_map`` and the :func:`_content` of its normals, both kept on disk by the map's
    description (and image file): hashing the normals again at each preparation took as long as
    the rest of it."""
    try:
        source = (Path(base_dir) / spec.file).read_bytes() if spec.file else b""
    except OSError:
        bump = make_bump_map(spec, base_dir, where)   # which names what is wrong with the file
        return bump, _content(bump)
    key = cache.digest(repr(spec), source, _MAP_CODE)
    entry = _ASSETS.load(key)
    if entry is not None and set(entry) == {"normals", "content"}:
        return BumpMap(entry["normals"], spec.repeat, spec.filter), str(entry["content"])
    bump = make_bump_map(spec, base_dir, where)
    content = _content(bump)
    _ASSETS.store(key, {"normals": bump.values, "content": np.array(content)})
    return bump, content


def _palette(cfg, key, bump: BumpMap) -> Palette:
    """The palette of one bump map (each map gets its own, selected per triangle), cached
    in memory and on disk by the map's content."""
    if key not in _PALETTES:
        if len(_PALETTES) > 16:
            _PALETTES.clear()
        _PALETTES[key] = _stored_palette(cfg, key, bump)
    return _PALETTES[key]


def _stored_palette(cfg, key, bump: BumpMap) -> Palette:
    disk_key = cache.digest(key, _PALETTE_CODE)
    entry = _ASSETS.load(disk_key)
    if entry is not None:
        return Palette(entry["normals"], entry["codes"], entry["indices"], float(entry["mean_error_deg"]),
                       float(entry["max_error_deg"]))
    made = build_palette(cfg, bump.values)
    _ASSETS.store(disk_key, {"normals": made.normals, "codes": made.codes, "indices": made.indices,
                             "mean_error_deg": np.float64(made.mean_error_deg),
                             "max_error_deg": np.float64(made.max_error_deg)})
    return made
