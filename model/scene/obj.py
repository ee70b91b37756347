"""Wavefront OBJ meshes: positions, normals, UVs and polygonal faces.

Read: ``v``, ``vt``, ``vn``, ``f`` (any polygon, fan-triangulated; indices
``v``, ``v/vt``, ``v//vn``, ``v/vt/vn``, negative = relative), and the
structure statements ``o``, ``g``, ``s``, ``mtllib``, ``usemtl``, which carry
no geometry (materials come from the scene file). Anything else (lines,
points, curves, surfaces) is an error naming the line. Faces without
normals get area-weighted vertex normals; faces without UVs get (0, 0),
which makes their bump frames degenerate (counted by the geometry stage).
"""

from __future__ import annotations

import math

import numpy as np

from gbump.model.errors import SceneError
from gbump.model.files import input_file
from gbump.model.scene.toml_reader import too_short
from gbump.model.scene.mesh import Mesh, smooth_normals

__all__ = ["read_obj", "parse_obj"]

_IGNORED = {"o", "g", "s", "mtllib", "usemtl"}


def read_obj(path) -> Mesh:
    path = input_file(path, "OBJ file", SceneError)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as e:
        raise SceneError(f"{path}: cannot read OBJ file: {e}") from None
    return parse_obj(text, str(path))


def _numbers(parts, count_range, where, what):
    lo, hi = count_range
    if not lo <= len(parts) <= hi:
        raise SceneError(f"{where}: '{what}' needs {lo} to {hi} numbers, not {len(parts)}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise SceneError(f"{where}: '{what}' has a value that is not a number: {' '.join(parts)}") from None
    if not all(math.isfinite(v) for v in values):
        raise SceneError(f"{where}: '{what}' has a NaN or infinite value")
    return values


def parse_obj(text: str, source: str = "<obj>") -> Mesh:
    positions, uvs, normals = [], [], []
    corners = []  # (v, vt, vn) per corner, 0-based, -1 = absent
    faces = []    # corner counts
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        head, *parts = line.split()
        where = f"{source}: line {number}"
        if head == "v":
            positions.append(_numbers(parts, (3, 4), where, "v")[:3])
        elif head == "vt":
            uvs.append((_numbers(parts, (1, 3), where, "vt") + [0.0])[:2])
        elif head == "vn":
            normal = _numbers(parts, (3, 3), where, "vn")
            if too_short(normal):
                raise SceneError(f"{where}: 'vn' {too_short(normal)}")
            normals.append(normal)
        elif head == "f":
            if len(parts) < 3:
                raise SceneError(f"{where}: a face needs at least 3 corners, not {len(parts)}")
            sizes = (len(positions), len(uvs), len(normals))
            corners.extend(_corner(p, sizes, where) for p in parts)
            faces.append(len(parts))
        elif head not in _IGNORED:
            raise SceneError(f"{where}: cannot read '{head}' statements (only v, vt, vn, f and o, g, s, mtllib, usemtl)")
    if not faces:
        raise SceneError(f"{source}: the OBJ file has no faces")
    return _build(np.array(positions).reshape(-1, 3), np.array(uvs).reshape(-1, 2),
                  np.array(normals).reshape(-1, 3), np.array(corners, dtype=np.int64), np.array(faces), source)


def _corner(token, sizes, where):
    fields = token.split("/")
    if len(fields) > 3 or fields[0] == "":
        raise SceneError(f"{where}: cannot read face corner '{token}'")
    out = []
    for k, name in enumerate(("vertex", "texture coordinate", "normal")):
        text = fields[k] if k < len(fields) else ""
        if text == "":
            out.append(-1)
            continue
        try:
            index = int(text)
        except ValueError:
            raise SceneError(f"{where}: face corner '{token}' has a {name} index that is not an integer") from None
        resolved = index - 1 if index > 0 else sizes[k] + index
        if index == 0 or not 0 <= resolved < sizes[k]:
            raise SceneError(f"{where}: face corner '{token}' names {name} {index}, which does not exist")
        out.append(resolved)
    return out


def _build(positions, uvs, normals, corners, faces, source):
    has_uv, has_normal = corners[:, 1] >= 0, corners[:, 2] >= 0
    if has_uv.any() and not has_uv.all():
        raise SceneError(f"{source}: some face corners have texture coordinates and some have none")
    if has_normal.any() and not has_normal.all():
        raise SceneError(f"{source}: some face corners have normals and some have none")
    unique, index = np.unique(corners, axis=0, return_inverse=True)
    index = index.ravel()
    # Fan triangulation: corner 0 with each following pair, for every polygon at once.
    starts = np.concatenate([[0], np.cumsum(faces)[:-1]])
    fan = np.repeat(starts, faces - 2)
    offsets = np.arange(len(fan)) - np.repeat(np.cumsum(faces - 2) - (faces - 2), faces - 2)
    tri = np.stack([index[fan], index[fan + offsets + 1], index[fan + offsets + 2]], 1)
    p = positions[unique[:, 0]]
    uv = uvs[unique[:, 1]] if has_uv.all() else np.zeros((len(unique), 2))
    if has_normal.all():
        n = normals[unique[:, 2]]
        n = n / np.linalg.norm(n, axis=1)[:, None]  # no normal is too short: each 'vn' was checked
    else:
        n = smooth_normals(p, tri)
    return Mesh(p, n, uv, tri).check(source)
