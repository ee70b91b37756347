"""An adversarial search for the worst errors of the fixed fragment stage against the float one.

``tests/test_bounds_adversarial.py`` holds every bound to what it finds, and
``gbump bench bounds`` (``testbench/bench/bounds.py``) prints the table.

Each search builds the inputs that the bound's derivation says are worst
(docs/numerics.md, "How tight the bounds are") and many random variations
around them, runs the model's stage functions or the whole stage, and
returns the largest error it finds. ``size`` scales every search: the
tests run a small one, ``make verify`` a large one.

- ``dot_search``: normals whose three components all round by almost half an
  LSB, vectors along that error (and, among many tilts, the ones whose own
  rounding points along the normal);
- ``specular_search``: normals whose rounding error lies along themselves,
  half vectors tilted from them to every B·H where the profile of the bound
  is near its top (just below a table step, highlight peaks), both signs;
- ``output_search``: n copies of the worst light at the intensity where n
  of them fill the sum, full light colours half an LSB beside a code,
  diffuse lights at grazing and full incidence, the texel and the Gouraud
  colour at their rounding corners; on half the triangles the roundings
  lined up: the diffuse light along the normal's error, colours whose sums
  round most, texels a few codes below full.
"""

from __future__ import annotations

import functools

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.bounds import fragment_error_bound, specular_profile
from gbump.model.spec.fixedpoint import decode_signed, round_shift, signed_code, signed_scale
from gbump.model.spec.fragment import (diffuse_intensity, dot_value, fragment_stage_fixed, fragment_stage_float,
                                       power_address, raw_dot, specular_intensity)
from gbump.model.spec.power_table import power_table
from gbump.model.spec.quantize import quantize_stream
from gbump.model.spec.records import FloatFragmentStream, float_fragment_dtype, float_triangle_dtype
from gbump.testbench.simulation.stimulus import unit

__all__ = ["CONFIGS", "SHININESS", "SIZE", "dot_search", "specular_search", "output_search", "search_all"]

# The configurations and shininess values of the search (make verify runs them all).
CONFIGS = {
    "default": EngineConfig(),
    "nearest": EngineConfig(power_interp="nearest", normal_bits=10, power_data_bits=9),
    "log": EngineConfig(power_addressing="log"),
    "log-nearest": EngineConfig(power_addressing="log", power_interp="nearest"),
    "narrow": EngineConfig(normal_bits=8, vector_bits=10, light_bits=10, intensity_frac_bits=8, power_addr_bits=6,
                           power_data_bits=8, power_weight_bits=4),
    "classic": EngineConfig(pipeline_order="texture-blend", normal_bits=12, power_addr_bits=9),
}
SHININESS = [0.5, 1.0, 8.0, 32.0, 128.0, 1024.0]
SIZE = 32   # the search of make verify and of gbump bench bounds


def _error(cfg, normals):
    return decode_signed(signed_code(normals, cfg.normal_bits), cfg.normal_bits) - normals


def _big_error_normals(cfg, count, rng, radial=False):
    """Unit normals whose quantization error is large: every component near half an LSB,
    or (``radial``) the error pointing along the normal itself. Each search draws from one
    pool per normal width (made once: the candidates cost more than the search itself)."""
    pool = _pool(cfg.normal_bits, 4 * count, radial)
    return pool[rng.permutation(len(pool))[:count]]


@functools.cache
def _pool(normal_bits, count, radial):
    cfg, rng = EngineConfig(normal_bits=normal_bits), np.random.default_rng(normal_bits)
    lsb = 1.0 / signed_scale(cfg.normal_bits)
    found = []
    total = 0
    while total < count:
        normals = unit(rng.normal(size=(200_000, 3)))
        normals[:, 2] = np.abs(normals[:, 2])
        error = _error(cfg, normals)
        if radial:
            score = np.abs(np.einsum("ij,ij->i", error, normals)) / lsb
        else:
            score = np.abs(error).min(axis=1) / lsb
        keep = normals[np.argsort(-score)[:max(count // 4, 16)]]
        found.append(keep)
        total += len(keep)
    return np.vstack(found)[:count]


def _tilted(normals, toward, cosines):
    """Unit vectors at B·V = ``cosines`` from each normal, tilted towards ``toward``'s part across it."""
    across = toward - np.einsum("ij,ij->i", toward, normals)[:, None] * normals
    across = unit(across + 1e-12 * np.array([1.0, 0.0, 0.0]))
    return normals * cosines[:, None] + across * np.sqrt(np.clip(1 - cosines ** 2, 0, 1))[:, None]


def dot_search(cfg: EngineConfig, size: int, rng) -> dict:
    """The largest dot-product and diffuse-intensity errors found."""
    normals = np.repeat(_big_error_normals(cfg, size, rng), 64, axis=0)
    error = _error(cfg, normals)
    jitter = rng.normal(size=normals.shape) * rng.choice([0.0, 1e-3, 1e-2, 5e-2], (len(normals), 1))
    vectors = unit(error / np.linalg.norm(error, axis=1, keepdims=True) + jitter)
    # Diffuse corners too: grazing (B·L just above 0) and full (B·L = 1) incidence.
    cos = rng.choice([1.0, 1e-3, 0.5], len(normals)) * (1 - rng.random(len(normals)) * 1e-3)
    vectors = np.vstack([vectors, _tilted(normals, error, cos)])
    normals = np.vstack([normals, normals])
    codes = signed_code(normals, cfg.normal_bits)
    exact = np.einsum("ij,ij->i", normals, vectors)
    # B·H at vector_bits (the bound's dot), B·L at light_bits (the diffuse intensity's).
    dot = raw_dot(codes, signed_code(vectors, cfg.vector_bits))
    fd = diffuse_intensity(cfg, raw_dot(codes, signed_code(vectors, cfg.light_bits))) / cfg.intensity_one
    return {"dot": float(np.abs(dot_value(cfg, dot, "specular") / 2.0 ** cfg.dot_frac_bits - exact).max()),
            "diffuse": float(np.abs(fd - np.clip(exact, 0, 1)).max())}


def _specular_candidates(cfg, shininess, size, rng, top=0.9):
    """Normals, half vectors and their fixed and float fs, where the bound's profile is near its top."""
    bound = fragment_error_bound(cfg, shininess, 1)
    profile = specular_profile(cfg, shininess, bound.dot)
    region = profile.bound
    grid = np.linspace(0.0, 1.0, len(region) + 1)
    hot = np.flatnonzero(region >= top * region.max())
    # Errors along the normal matter near B·H = 1, errors across it near B·H = 0.
    normals = np.repeat(np.vstack([_big_error_normals(cfg, size // 2 + 1, rng, radial=True),
                                   _big_error_normals(cfg, size // 2 + 1, rng)]), 256, axis=0)
    cells = rng.choice(hot, len(normals))
    cosines = grid[cells] + rng.random(len(normals)) * (grid[1] - grid[0])
    cosines = np.where(rng.random(len(normals)) < 0.1, 1.0 - rng.random(len(normals)) * 1e-9, cosines)
    error = _error(cfg, normals)
    toward = error * rng.choice([-1.0, 1.0], (len(normals), 1))
    halves = _tilted(normals, toward, cosines)
    return normals, halves


def _specular_errors(cfg, shininess, normals, halves):
    table = power_table(cfg, shininess)[None, :]
    dot = raw_dot(signed_code(normals, cfg.normal_bits), signed_code(halves, cfg.vector_bits))
    fs = specular_intensity(cfg, table, np.zeros(len(dot), np.intp), power_address(cfg, dot)) / cfg.intensity_one
    exact = np.clip(np.einsum("ij,ij->i", normals, halves), 0, 1) ** shininess
    return fs - exact, exact


def specular_search(cfg: EngineConfig, shininess: float, size: int, rng) -> float:
    """The largest fs error found."""
    normals, halves = _specular_candidates(cfg, shininess, size, rng)
    err, _ = _specular_errors(cfg, shininess, normals, halves)
    return float(np.abs(err).max())


def _worst_light_at(cfg, shininess, target, size, rng, sign, fill=False, diffuse=0.0):
    """Normal and half vector whose fs error (of ``sign``) is largest with a float fs of at most ``target``.

    ``fill``: instead, the one whose fs on the side ``sign`` favours reaches ``target`` (the fixed
    fs for ``sign > 0``, the float one otherwise) while the other side's is least: m such lights
    just saturate one side's sum and leave the other's as low as it can be. ``diffuse``: also
    the best by that score plus ``diffuse`` times the normal's error across itself (what a
    grazing light's fd errs by, for no intensity).
    """
    x = target ** (1.0 / shininess) if shininess else 1.0
    # Errors along the normal matter near B·H = 1, errors across it near B·H = 0.
    normals = np.repeat(np.vstack([_big_error_normals(cfg, size // 2 + 1, rng, radial=True),
                                   _big_error_normals(cfg, size // 2 + 1, rng)]), 256, axis=0)
    spread = 8.0 / (cfg.power_entries - 1)
    cosines = np.clip(x - rng.random(len(normals)) * spread, 0, 1)
    halves = _tilted(normals, _error(cfg, normals) * rng.choice([-1.0, 1.0], (len(normals), 1)), cosines)
    err, exact = _specular_errors(cfg, shininess, normals, halves)
    if fill:
        high, low = (exact + err, exact) if sign > 0 else (exact, exact + err)
        score = np.where(high >= target, -low, -np.inf)
    else:
        score = np.where(exact <= target, sign * err, -np.inf)
    best = np.argsort(-score)[:8]
    if diffuse:
        error = _error(cfg, normals)
        across = np.linalg.norm(error - np.einsum("ij,ij->i", error, normals)[:, None] * normals, axis=1)
        best = np.concatenate([best, np.argsort(-(score + diffuse * across))[:8]])
    return normals[best], halves[best], exact[best]


def output_search(cfg: EngineConfig, shininess: float, lights: int, size: int, rng) -> float:
    """The largest output error (colour codes) found with ``lights`` enabled lights.

    The bound's worst case: m lights at their worst intensity error where m of
    them fill the sum (full colour), the other n - m "dark" (fs = 1, a colour
    half an LSB beside code 0 or 1), every diffuse light at full incidence
    with a colour half an LSB beside a small code, or grazing along the
    normal's error with a full one, all errors one way.
    """
    worst = 0.0
    # Where one light errs most (below fs = 1 for s < 1: x**s is steep near 0).
    profile = specular_profile(cfg, shininess, fragment_error_bound(cfg, shininess, 1).dot)
    peak = float(profile.least[np.argmax(profile.bound)]) if shininess else 1.0
    # And grazing (B·H a few normal LSBs): at low shininess the error there costs no intensity.
    graze = (4.0 / signed_scale(cfg.normal_bits)) ** shininess
    targets = lambda m: [(t, False) for t in sorted({min(1.0, 1.0 / m), min(1.0, 0.95 / m),  # noqa: E731
                                                        min(1.0, 1.02 * peak + 1e-4), graze})] + [(1.0 / m, True)]
    for sign in (-1.0, 1.0):
        for m in range(1, lights + 1):
            for target, fill in targets(m):
                normals, halves, _ = _worst_light_at(cfg, shininess, target, size, rng, sign, fill,
                                                     lights / m * cfg.diffuse_unit)
                worst = max(worst, _output_variants(cfg, shininess, lights, m, normals, halves, sign, size, rng))
    return worst


def _beside(code, sign, cmax):
    """Colours half an LSB beside ``code`` that quantize to the side ``sign`` wants."""
    return np.clip(code - sign * (0.5 - 1e-6), 0, cmax) / cmax


def _output_variants(cfg, shininess, n, m, normals, halves, sign, size, rng):
    """One fragment per triangle: m worst lights and n - m dark ones, colours at their rounding corners."""
    count = 2 * size
    cmax = cfg.color_max
    pick = rng.integers(0, len(normals), count)
    normal, half = normals[pick], halves[pick]
    tri = np.zeros(count, dtype=float_triangle_dtype(cfg))
    worst = np.arange(n) < m
    if cfg.specular_unit:
        tri["half"] = np.where(worst[None, :, None], half[:, None, :], normal[:, None, :])
    # Full incidence, grazing, or anywhere between (a fraction for the roundings to meet); or
    # tilted along the normal's error (its sign), grazing (each light errs most for no
    # intensity) or anywhere, with colours that make the sums round most.
    cosine = rng.choice([1.0, 1e-3, -1.0], count, p=[0.5, 0.1, 0.4])
    cosine = np.where(cosine < 0, rng.random(count), cosine)
    aligned = rng.random(count) < 0.5
    graze = rng.uniform(-1.0, 1.0, count) * 4.0 / signed_scale(cfg.normal_bits)
    toward = np.where(aligned[:, None], sign * _error(cfg, normal), rng.normal(size=normal.shape))
    cosine = np.where(aligned, np.where(rng.random(count) < 0.5, graze, rng.random(count)), cosine)
    light = np.where((cosine == 1.0)[:, None], normal, _tilted(normal, toward, cosine))
    light[aligned] = _erring_light(cfg, normal[aligned], toward[aligned], cosine[aligned], sign, rng)
    if cfg.diffuse_unit:
        tri["light"] = light[:, None, :]
    top = cmax if sign > 0 else cmax - 1
    spec = np.where(worst[None, :], top, 1 if sign > 0 else 0) + np.zeros((count, 1), np.int64)
    # Small codes (the specular sum fills the output), or large ones whose sum, on a Gouraud
    # code below it, lands on a lit colour that the texel's product rounds most.
    small = rng.integers(1 if sign > 0 else 0, 3, (count, 1))
    large = cmax - rng.integers(0, cmax // (2 * n) + 1, (count, 1)) // 1
    diffuse = np.where(rng.random((count, 1)) < 0.5, small, np.maximum(large // n, 1))
    if not cfg.specular_unit:
        diffuse = np.floor(rng.random((count, 1)) * cmax / n).astype(np.int64)
    # The aligned triangles' colours: the ones whose sum rounds most the way of ``sign``, within a
    # share of the output (the rest is left to the other sum and the Gouraud colour).
    share = rng.choice([1.0, 0.5, 0.25, 0.1, 0.02], count)
    fd_fixed, fd_float = _intensities(cfg, shininess, normal, light, diffuse=True)
    diffuse[aligned, 0] = _rounding_colour(cfg, n * fd_fixed, n * fd_float, 0, 0, share, sign)[aligned]
    fs_fixed, fs_float = _intensities(cfg, shininess, normal, half)
    dark_fixed, dark_float = _intensities(cfg, shininess, normal, normal)
    dark = spec[:, -1] if m < n else np.zeros(count, np.int64)
    colour = _rounding_colour(cfg, m * fs_fixed, m * fs_float, (n - m) * dark_fixed * dark,
                              (n - m) * dark_float * _float_colour(dark, sign, cmax), 1.0 - share, sign)
    spec[aligned] = np.where(worst[None, :], colour[:, None], spec)[aligned]
    for unit, codes in (("specular", spec), ("diffuse", diffuse)):
        if unit in cfg.units:
            tri[f"{unit}_color"] = np.broadcast_to(_beside(codes, sign, cmax)[:, :, None], (count, n, 3))
    tri["enable"] = (1 << n) - 1
    tri["shininess"] = shininess
    # Every Gouraud code on every triangle: the one whose lit colour, times the texel, rounds by
    # almost half a code (the same codes on both sides, as the bound assumes).
    codes = cmax + 1
    frag = np.zeros(count * codes, dtype=float_fragment_dtype(cfg))
    frag["triangle"] = np.repeat(np.arange(count), codes)
    frag["normal"] = np.repeat(normal, codes, axis=0)
    texel = rng.choice([cmax, cmax - 1, cmax - 1, cmax - 2], count)
    texel = np.where(rng.random(count) < 0.25, rng.integers(cmax // 2, cmax + 1, count), texel)
    # A texel a few codes below full rounds most on a small lit colour, leaving the output's room.
    texel = np.where(aligned & (rng.random(count) < 0.5), cmax - rng.integers(1, 25, count), texel)
    frag["texel"] = (np.repeat(texel, codes) / cmax)[:, None]
    frag["gouraud"] = (np.tile(np.arange(codes), count) / cmax)[:, None]
    floats = FloatFragmentStream(cfg, tri, frag)
    return float(np.abs(fragment_stage_fixed(quantize_stream(floats)) - fragment_stage_float(floats) * cmax).max())


def _erring_light(cfg, normals, toward, cosines, sign, rng, tries=32):
    """Per normal, of ``tries`` light vectors tilted towards ``toward`` near B·L = ``cosines``
    (and jittered, for the light's own rounding), the one whose fd errs most the way of ``sign``."""
    count = len(normals)
    jitter = rng.normal(size=(count * tries, 3)) * rng.choice([0.0, 1e-3, 1e-2], (count * tries, 1))
    spread = rng.uniform(-1.0, 1.0, count * tries) * 2.0 / signed_scale(cfg.normal_bits)
    lights = _tilted(np.repeat(normals, tries, axis=0), np.repeat(toward, tries, axis=0) + jitter,
                     np.clip(np.repeat(cosines, tries) + spread, -1.0, 1.0))
    fixed, exact = _intensities(cfg, 0.0, np.repeat(normals, tries, axis=0), lights, diffuse=True)
    score = (sign * (fixed / cfg.intensity_one - exact)).reshape(count, tries)
    return lights.reshape(count, tries, 3)[np.arange(count), np.argmax(score, axis=1)]


def _intensities(cfg, shininess, normals, vectors, diffuse=False):
    """One light's fixed intensity (codes of U1.f) and float intensity at each (normal, vector)."""
    if diffuse:
        dot = raw_dot(signed_code(normals, cfg.normal_bits), signed_code(vectors, cfg.vector_bits))
        return diffuse_intensity(cfg, dot), np.clip(np.einsum("ij,ij->i", normals, vectors), 0, 1)
    err, exact = _specular_errors(cfg, shininess, normals, vectors)
    return np.rint((err + exact) * cfg.intensity_one).astype(np.int64), exact


def _float_colour(code, sign, cmax):
    """The float colour (in codes) of :func:`_beside`."""
    return _beside(code, sign, cmax) * cmax


def _rounding_colour(cfg, fixed, exact, fixed_rest, exact_rest, share, sign):
    """Per row, the colour code c whose sum ``fixed·c + fixed_rest`` (U1.f intensity codes times
    colour codes), rounded to a code and saturated, errs most the way of ``sign`` against the float sum
    ``exact·c' + exact_rest`` (c' the float colour half an LSB beside c), with the float sum at
    most ``share`` of full colour."""
    cmax, f = cfg.color_max, cfg.intensity_frac_bits
    codes = np.arange(cmax + 1)[None, :]
    fixed_sum = np.minimum(round_shift(fixed[:, None] * codes + np.asarray(fixed_rest)[..., None], f), cmax)
    exact_sum = exact[:, None] * _float_colour(codes, sign, cmax) + np.asarray(exact_rest, dtype=float)[..., None]
    score = np.where(exact_sum <= share[:, None] * cmax, sign * (fixed_sum - exact_sum), -np.inf)
    return np.argmax(score, axis=1)


def search_all(cfg: EngineConfig, shininess: float, lights, size: int, seed: int = 0) -> dict:
    """Found worst case per bounded quantity, beside its bound: ``{name: (found, bound)}``."""
    rng = np.random.default_rng(seed)
    direct = cfg.replace(normal_source="direct")
    one = fragment_error_bound(direct, shininess, 1)
    found = dot_search(direct, size, rng)
    rows = {"dot": (found["dot"], one.dot), "diffuse": (found["diffuse"], one.diffuse)}
    if cfg.specular_unit and shininess != 0:
        rows["specular"] = (specular_search(direct, shininess, size, rng), one.specular)
    for n in lights:
        bound = fragment_error_bound(direct.replace(n_lights=max(n, direct.n_lights)), shininess, n).output_lsb
        rows[f"output_{n}"] = (output_search(direct.replace(n_lights=n), shininess, n, size, rng), bound)
    return rows
