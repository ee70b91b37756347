"""Worst-case error of the fixed-point fragment stage against the float stage.

The derivation is in ``docs/numerics.md``; this module is its executable
form, so that tests, benchmarks and the documentation quote one number.
All bounds are in units of 1.0 unless a name ends in ``_lsb`` (output codes).

The inputs of the comparison: the float stage gets unit normals, unit L and
H, and slot colours in [0, 1] with each light's k in [0, 1] folded in (``k·Ld``,
``k·Ls``); the fixed stage gets their quantizations (``signed_code``/``unorm_code``)
and the same Gouraud colour and texel codes. The folded colour rounds once, by half
a colour LSB whatever k is, so k adds no error term of its own.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict
from typing import NamedTuple

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.spec.fixedpoint import signed_scale
from gbump.model.spec.power_table import check_shininess
from gbump.model.spec.record_fields import interpolates
from gbump.model.values import value

__all__ = ["StageBounds", "SpecularProfile", "fragment_error_bound", "power_modulus", "specular_profile",
           "dda_error_bound"]


@value
class StageBounds:
    """What :func:`fragment_error_bound` gives: the largest error of each quantity of the fragment
    stage against its float counterpart, up to the output colour."""

    normal: float        # |B_q - B|, vector norm
    vector: float        # |H_q - H|
    dot: float           # |B_q·H_q - B·H|
    light: float         # |L_q - L| (light_bits)
    light_dot: float     # |B_q·L_q - B·L|
    diffuse: float       # |fd_q - fd|
    specular: float      # |fs_q - fs|, at its worst value (fs near 1)
    diffuse_term: float  # one light's |fd_q (k Ld)_q - fd k Ld|
    specular_term: float
    diffuse_sum: float   # the diffuse sum of the enabled lights (alone; classic order: both sums)
    specular_sum: float  # the specular sum, each light's error coupled to its intensity
    lit: float           # diffuse sum on the Gouraud colour, after rounding (or both sums, classic order)
    textured: float      # after the texture modulation (paper order)
    output: float        # final colour
    output_lsb: float    # the same in output codes
    lights: int          # enabled lights the bound is for

    def as_dict(self):
        return asdict(self)


def power_modulus(shininess: float, delta: float) -> float:
    """``sup |u**s - v**s|`` over u, v in [0, 1] with ``|u - v| <= delta``."""
    return float(_modulus(check_shininess(shininess), 0.0, 1.0, np.asarray(delta, dtype=np.float64)))


def _modulus(s, lo, hi, delta):
    """``sup |u**s - v**s|`` over u, v in [lo, hi] ∩ [0, 1] with ``|u - v| <= delta`` (arrays).

    ``x**s`` is monotone, convex for s >= 1 and concave below: the largest
    difference over a fixed distance sits at the top end, or at the bottom end.
    """
    lo, hi = np.clip(lo, 0.0, 1.0), np.clip(hi, 0.0, 1.0)
    delta = np.clip(delta, 0.0, None)
    if s == 0:
        return np.zeros(np.broadcast(lo, hi, delta).shape)
    if s >= 1:
        return hi ** s - np.maximum(lo, hi - delta) ** s
    return np.minimum(hi, lo + delta) ** s - lo ** s


def _chord_error(s, u, v):
    """``sup |chord - x**s|`` on each segment [u, v]: the error of linear interpolation of exact samples.

    The largest gap is where the slope ``s x**(s-1)`` equals the chord's.
    """
    if s in (0.0, 1.0):
        return np.zeros(len(u))
    slope = (v ** s - u ** s) / (v - u)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        x = np.clip(np.nan_to_num((slope / s) ** (1.0 / (s - 1.0)), nan=0.0, posinf=1.0), u, v)
    return np.abs(u ** s + slope * (x - u) - x ** s)


# Relative and absolute slack on float64 evaluations of the bound's closed forms.
_EPS = 1e-12


_GRID = 1 << 19   # intervals of B·H on which the specular profile is evaluated
_BINS = 1 << 10   # intervals of fs on which the profile is handed to the sum


class SpecularProfile(NamedTuple):
    """Per interval [a, b] of a fine grid of the float B·H: the float fs there lies in
    [least, most], the fixed fs in [least_fixed, most_fixed], ``fs_q - fs <= up`` and
    ``fs - fs_q <= down``."""

    least: np.ndarray
    most: np.ndarray
    least_fixed: np.ndarray
    most_fixed: np.ndarray
    up: np.ndarray
    down: np.ndarray
    # The same errors as functions of the fixed fs: per cell of the grid (interpolation), or per
    # entry (the nearest entry: the fixed fs is one of the entries, least = most), and the range
    # of the float fs there (the cell's, or the float fs that read the entry).
    fixed: tuple = ()

    @property
    def bound(self) -> np.ndarray:
        """``|fs_q - fs|`` at most."""
        return np.maximum(self.up, self.down)


# What the profile depends on: the widths of the dot product and the power generator.
_PROFILE_FIELDS = ("normal_bits", "vector_bits", "intensity_frac_bits", "power_addr_bits", "power_data_bits",
                   "power_interp", "power_addressing", "power_weight_bits")


def specular_profile(cfg: EngineConfig, shininess: float, dot_error: float) -> SpecularProfile:
    """The power-table read's error against the float fs, as a function of fs (read-only arrays,
    computed once per generator, shininess and dot error: a few seconds each)."""
    return _profile(tuple(getattr(cfg, name) for name in _PROFILE_FIELDS), float(shininess), float(dot_error))


@functools.lru_cache(maxsize=16)
def _profile(fields, shininess, dot_error) -> SpecularProfile:
    # The specular unit's widths alone: an engine without the diffuse unit, so that L's width,
    # which the profile does not read, cannot make the configuration contradict itself.
    cfg = EngineConfig(**dict(zip(_PROFILE_FIELDS, fields)), diffuse_unit=False, specular_unit=True)
    profile = _specular_profile(cfg, shininess, dot_error)
    for array in (*profile[:-1], *profile.fixed):
        array.setflags(write=False)
    return profile


def _specular_profile(cfg: EngineConfig, shininess: float, dot_error: float) -> SpecularProfile:
    """The power-table read's error against the float fs, as a function of fs.

    Returns a :class:`SpecularProfile`: on each interval [a, b] of a fine
    grid of the float B·H, the range of the float fs and of the fixed fs,
    and a bound on ``|fs_q - fs|`` for every fragment whose float B·H lies in it.
    ``docs/numerics.md`` ("The specular generator") derives it: the fixed
    stage reads the table at a B·H within ``reach`` of the float one; the
    read of the loaded (rounded) entries, g, is monotone (the nearest entry,
    or the interpolation between two), so the fixed fs lies between
    g(a - reach) and g(b + reach), up to the interpolation's rounding.
    """
    from gbump.model.spec.power_table import power_samples, power_table

    s = check_shininess(shininess)
    # The entries as loaded (rounded): their read is monotone as x**s is.
    order = np.argsort(power_samples(cfg), kind="stable")
    samples = power_samples(cfg)[order]
    values = power_table(cfg, s)[order] / cfg.power_one
    x = np.linspace(0.0, 1.0, _GRID + 1)
    a, b = x[:-1], x[1:]
    f = lambda t: np.clip(t, 0.0, 1.0) ** s  # noqa: E731
    if cfg.power_interp == "linear":
        # The weight rounds by half its LSB of the step at hand (the steps of log addressing differ).
        steps = np.diff(samples)
        local = _range_max(steps, np.searchsorted(samples, a - dot_error, "right") - 1,
                           np.searchsorted(samples, b + dot_error, "left"))
        reach = dot_error + local * 2.0 ** -(cfg.power_weight_frac + 1)
        g = lambda t: np.interp(t, samples, values)  # noqa: E731
        up = _gap(samples, values, s, a, b, reach)
        down = _gap(samples, values, s, a, b, -reach)
        least_read, most_read = g(a - reach), g(b + reach)
        per_entry = None
    else:
        reach = dot_error
        # The nearest sample: a step function that steps at the midpoints between samples.
        mids = np.concatenate([[-np.inf], 0.5 * (samples[1:] + samples[:-1]), [np.inf]])
        nearest = lambda t: np.clip(np.searchsorted(mids, t, "right") - 1, 0, len(samples) - 1)  # noqa: E731
        top, bottom = nearest(b + reach), nearest(a - reach)
        # g(x + r) reaches its value at b + r from the step below that sample on.
        up = values[top] - f(np.maximum(a, mids[top] - reach))
        down = f(np.minimum(b, mids[bottom + 1] + reach)) - values[bottom]
        least_read, most_read = values[bottom], values[top]
        # Entry k is read for float x within ``reach`` of its step [mids[k], mids[k + 1]).
        below, above = f(mids[:-1] - reach), f(mids[1:] + reach)
        per_entry = (values, values, values - below, above - values, below, above)
    shift = cfg.power_data_bits - 1 + cfg.power_weight_frac - cfg.intensity_frac_bits
    rounding = 2.0 ** -(cfg.intensity_frac_bits + 1) if shift > 0 and s != 0 else 0.0
    widen = lambda e: np.maximum(e, 0.0) * (1 + _EPS) + rounding + _EPS  # noqa: E731
    least_fixed, most_fixed, up, down = np.maximum(least_read - rounding, 0.0), most_read + rounding, widen(up), widen(down)
    fixed = (least_fixed, most_fixed, up, down, f(a), f(b)) if per_entry is None else (
        per_entry[0], per_entry[1], widen(per_entry[2]), widen(per_entry[3]), per_entry[4], per_entry[5])
    return SpecularProfile(f(a), f(b), least_fixed, most_fixed, up, down, fixed)


def _gap(samples, values, s, a, b, shift):
    """``sup |g(x + shift) - x**s|`` over x in [a, b] on the side of ``shift``'s sign (g above
    for shift > 0, below for shift < 0), exactly: g, the linear interpolation of the entries,
    is linear between samples, so on each piece the difference is convex or concave in x
    and its largest value sits at a piece's end (a cell's end, or a sample inside it) or
    where x**s has g's slope. A cell holds at most one sample (the finest step, 2**-16,
    is wider than a cell, 2**-19)."""
    sign = 1.0 if np.all(shift >= 0) else -1.0
    f = lambda t: np.clip(t, 0.0, 1.0) ** s  # noqa: E731
    h = lambda t: sign * (np.interp(t + shift, samples, values) - f(t))  # noqa: E731
    slopes = np.concatenate([[0.0], np.diff(values) / np.diff(samples), [0.0]])
    k = np.searchsorted(samples, a + shift, "right")        # the first sample above the cell's start
    inside = np.minimum(k, len(samples) - 1)
    kink = np.where((k < len(samples)) & (samples[inside] < b + shift), samples[inside] - shift, b)
    best = np.maximum(h(a), h(b))
    best = np.maximum(best, h(kink))
    if s not in (0.0, 1.0):
        # Where x**s has the slope m of the piece (left of the kink: slopes[k], right: slopes[k + 1]).
        for m, lo, hi in ((slopes[k], a, kink), (slopes[np.minimum(k + 1, len(slopes) - 1)], kink, b)):
            with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
                x = np.nan_to_num((m / s) ** (1.0 / (s - 1.0)), nan=0.0, posinf=1.0)
            best = np.maximum(best, h(np.clip(x, lo, hi)))
    return best


def _range_max(values, first, last):
    """``max(values[first:last + 1])`` per query (indices clipped into range): a sparse table."""
    values = np.asarray(values, dtype=np.float64)
    first = np.clip(first, 0, len(values) - 1)
    last = np.maximum(first, np.clip(last, 0, len(values) - 1))
    levels = [values]
    while (1 << len(levels)) <= len(values):
        prev, half = levels[-1], 1 << (len(levels) - 1)
        levels.append(np.maximum(prev[:-half], prev[half:]))
    k = np.floor(np.log2(last - first + 1)).astype(np.int64)
    out = np.zeros(len(first))
    for level in np.unique(k):
        rows = k == level
        out[rows] = np.maximum(levels[level][first[rows]], levels[level][last[rows] - (1 << level) + 1])
    return out


def _envelope(least, most, bound, other, above):
    """The error at intensity v is at most the largest bound of the intervals whose intensity
    range [least, most] holds v: a step function of v, as its value on each of ``_BINS``
    intervals of v. ``least`` and ``most`` are non-decreasing (the grid's order), so the
    intervals that meet a bin are a contiguous run of the grid: a range maximum.

    ``other`` = (least, most): the other side's intensity range on each interval. An error
    that puts the other side ``above`` v is at most that side's largest value less v (the
    run's last interval, less the bin's start), else v less its least (the bin's end less
    the run's first): at low intensity a large error cannot occur.
    """
    edges = np.linspace(0.0, 1.0, _BINS + 1)
    # Bin j holds v in [edges[j], edges[j+1]) (the last one also 1.0 and above).
    first = np.searchsorted(most, edges[:-1], "left")
    last = np.searchsorted(least, edges[1:], "left") - 1
    last[-1] = len(least) - 1
    meets = last >= first
    first_, last_ = np.minimum(first, len(least) - 1), np.clip(last, 0, len(least) - 1)
    top = np.append(edges[1:-1], max(1.0, float(most[-1])))
    cap = other[1][last_] - edges[:-1] if above else top - other[0][first_]
    values = np.where(meets, np.minimum(_range_max(bound, first, last), np.maximum(cap, 0.0) * (1 + _EPS) + _EPS), 0.0)
    return edges[:-1], values


# The grid of Lagrange multipliers (per unit of budget) over which the sums' bounds are least.
_LAMBDAS = np.concatenate([[0.0], np.geomspace(1e-7, 10.0, 600)])


def _sum_dual(kinds, color_error, lambdas=_LAMBDAS):
    """The dual of the error of a sum of light terms ``Σ I_j c_j`` under ``Σ I_j c_j <= budget``,
    per multiplier λ: the error is at most ``λ·budget + dual(λ)`` for every λ >= 0.

    ``kinds`` lists, per light, its intensity error as a step function of the
    intensity (``(v, e)``: at most ``e[i]`` on ``[v[i], v[i+1])``). A term
    errs by at most ``E(I) (c + e_c) + e_c I`` (``e_c`` the colour's
    quantization); ``dual(λ) = Σ_j max over (c, I) of [term_j - λ c I]``
    (the constraint's Lagrangian). Each light's error so counts only as far as
    its intensity and colour fit under the budget: n lights near fs = 1
    saturate the sum long before each reaches its worst.
    """
    lambdas = lambdas[:, None]
    dual = np.zeros(len(lambdas))
    # Lights of one kind share the list's entry: each distinct one is evaluated once.
    counts = {}
    for kind in kinds:
        counts[id(kind)] = (kind, counts.get(id(kind), (kind, 0))[1] + 1)
    for (v, e), count in counts.values():
        # The term is linear in c, and in I between steps: both ends of every step.
        v, e = np.concatenate([v, np.append(v[1:], 1.0)]), np.concatenate([e, e])
        lit = (e * (1 + color_error) + color_error * v - lambdas * v).max(axis=1)    # c = 1
        dark = (e * color_error + color_error * v).max()                            # c = 0
        dual += count * np.maximum(lit, dark)
    return dual


def _least(dual, lambdas=_LAMBDAS):
    """The bound ``min over λ of λ·budget + dual(λ)``, as a function of the budget."""
    return lambda budget: float((lambdas * budget + dual).min())


def _sum_error(kinds, color_error):
    """Error of a sum of light terms under ``Σ I_j c_j <= budget``, as a function of the budget
    (:func:`_sum_dual`)."""
    return _least(_sum_dual(kinds, color_error)) if kinds else (lambda budget: 0.0)


def _saturating_error(bounds):
    """The error of ``min(u, 1)`` against ``min(u', 1)`` (float u, fixed u'), from
    ``bounds[side, sign]``: the error of one sign (``"up"``: fixed above float,
    ``"down"``) under a budget on one side's u (``"float"``, ``"fixed"``), as a
    function of the budget.

    If both are at most 1.0, an error up is at most the bound of either side
    for budget 1, the fixed side's the tighter where a light's fixed fs runs
    far above its float one (a coarse table at high shininess: the fixed sum
    fills first), and an error down the same. If only u' exceeds 1.0, the
    error ε = 1 - u is at most u' - u, an error up under the float budget
    u = 1 - ε, so ε is at most the crossing of ε and that bound (bisection);
    only u above 1.0: the same with errors down under the fixed budget. Both
    above 1.0: no error.
    """
    def crossing(bound):
        lo, hi = 0.0, min(bound(1.0), 1.0)
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if mid < bound(1.0 - mid) else (lo, mid)
        return hi

    within = max(min(bounds["float", sign](1.0), bounds["fixed", sign](1.0)) for sign in ("up", "down"))
    return min(1.0, max(within, crossing(bounds["float", "up"]), crossing(bounds["fixed", "down"])))


def _saturating_sum_error(kinds, color_error):
    """The error of ``min(Σ, 1)``: ``kinds(side, sign)`` lists the lights' errors of one sign
    as step functions of the intensity of one side (:func:`_saturating_error`)."""
    return _saturating_error({(side, sign): _sum_error(kinds(side, sign), color_error)
                              for side in ("float", "fixed") for sign in ("up", "down")})


# The joint output bound takes λ <= 1 only: its saturated cases (docs/numerics.md) need it.
_JOINT = _LAMBDAS[_LAMBDAS <= 1.0]


def _output_error(diffuse_kinds, specular_kinds, color_error, rounding):
    """The error of the paper order's output ``min(min(C_g + D, 1)·T + S, 1)``, both sums at once.

    With u = L·T + S (L the lit colour) and u' its fixed value (three roundings
    of at most ``rounding`` each: lit, texture product, output), the error up
    under ``u <= budget`` is at most, for every λ in [0, 1],
    ``λ·budget + T·(dual_D(λ) + r) + r + dual_S(λ) + r``: the Lagrangian of
    the one budget both sums share, the diffuse sum's dual scaled by T <= 1
    (C_g >= 0 only helps). Under the fixed budget the roundings count
    ``(1 - λ)`` times. Saturations as in :func:`_saturating_error`; the lit
    colour's own clamp keeps each case within the same terms for λ <= 1.
    """
    def bound(side, sign):
        dual = _sum_dual(diffuse_kinds(side, sign), color_error, _JOINT) \
            + _sum_dual(specular_kinds(side, sign), color_error, _JOINT)
        dual = dual + 3 * rounding * ((1 - _JOINT) if side == "fixed" else 1.0)
        return _least(dual, _JOINT)

    return _saturating_error({(side, sign): bound(side, sign)
                              for side in ("float", "fixed") for sign in ("up", "down")})


def _constant(error):
    return (np.array([0.0]), np.array([error]))


def fragment_error_bound(cfg: EngineConfig, shininess: float, lights: int | None = None) -> StageBounds:
    """The bound for ``lights`` enabled lights (default: every slot) at one shininess, for any k
    in [0, 1] (folded into the colours, it rounds with them)."""
    n = cfg.n_lights if lights is None else lights
    f = cfg.intensity_frac_bits
    half_color = 0.5 / cfg.color_max
    # Each component rounds by at most half an LSB; ±1.0 are codes, so nothing
    # saturates for a unit vector.
    normal = math.sqrt(3.0) * 0.5 / signed_scale(cfg.normal_bits)

    def vector_and_dot(vector_name):
        # Each component rounds by half an LSB of the vector's own width.
        bits = cfg.vector_bits_of(vector_name)
        vector = math.sqrt(3.0) * 0.5 / signed_scale(bits)
        if interpolates(cfg):
            # Weights off by half an LSB each (the third takes up the other two's
            # error: 2 LSB in all) move a convex combination of unit vectors by at
            # most that much; the result then rounds by half an LSB per component.
            # Conservative for the vector that is not interpolated.
            vector += 2.0 ** -(cfg.interp_frac_bits - 1) + math.sqrt(3.0) * 0.5 / signed_scale(bits)
        # ``dot_value``: the truncated series of 1/((1-a)(1-b)) and its two floors.
        a, b = 2.0 ** -(cfg.normal_bits - 1), 2.0 ** -(bits - 1)
        frac = cfg.normal_bits + bits - 2
        rescale = (a * a + a * b + b * b) / ((1 - a) * (1 - b)) * (1 + normal) * (1 + vector) + 2.0 ** (1 - frac)
        return vector, normal + vector + normal * vector + rescale

    vector, dot = vector_and_dot("half")
    light, light_dot = vector_and_dot("light")
    round_f = 2.0 ** -(f + 1) if cfg.dot_frac_bits_of("diffuse") > f else 0.0
    diffuse = light_dot + round_f
    profile = specular_profile(cfg, shininess, dot)
    region = profile.bound
    specular = float(region.max())
    diffuse_term = diffuse + half_color + diffuse * half_color if cfg.diffuse_unit else 0.0
    specular_term = specular * (1 + half_color) + half_color if cfg.specular_unit else 0.0

    # Each light's error of one sign as a function of one side's intensity.
    least, most, up, down, least_float, most_float = profile.fixed
    floats, fixeds = (profile.least, profile.most), (least, most)
    # Per side and sign: the side's intensity range, the error, the other side's range and whether
    # that error puts the other side above (fixed above float is an error up).
    sides = {("float", "up"): (floats, profile.up, (profile.least_fixed, profile.most_fixed), True),
             ("float", "down"): (floats, profile.down, (profile.least_fixed, profile.most_fixed), False),
             ("fixed", "up"): (fixeds, up, (least_float, most_float), False),
             ("fixed", "down"): (fixeds, down, (least_float, most_float), True)}
    envelopes = {key: _envelope(*own, error, other, above) for key, (own, error, other, above) in sides.items()}

    def lights(diffuse_lights, specular_lights):
        return lambda side, sign: ([_constant(diffuse)] * diffuse_lights
                                   + [envelopes[side, sign]] * specular_lights)

    n_d, n_s = n * cfg.diffuse_unit, n * cfg.specular_unit
    if cfg.pipeline_order == "diffuse-texture-specular":
        diffuse_sum = _saturating_sum_error(lights(n_d, 0), half_color)
        specular_sum = _saturating_sum_error(lights(0, n_s), half_color)
        lit = diffuse_sum + half_color
        textured = lit + half_color
        # Both sums share the output's budget: bound together, never above the stages' sum.
        output = min(textured + (specular_sum + half_color if cfg.specular_unit else 0.0),
                     _output_error(lights(n_d, 0), lights(0, n_s), half_color, half_color))
    else:
        diffuse_sum = _saturating_sum_error(lights(n_d, n_s), half_color)
        specular_sum = 0.0
        lit = diffuse_sum + half_color
        textured = lit + half_color
        output = textured
    output = min(output, 1.0)  # both colours lie in [0, 1]
    return StageBounds(normal, vector, dot, light, light_dot, diffuse, specular, diffuse_term, specular_term,
                       diffuse_sum, specular_sum, lit, textured, output, output * cfg.color_max, n)


def dda_error_bound(cfg: EngineConfig, steps: int) -> float:
    """Worst |Gouraud code − exact screen-linear colour · color_max| of the colour DDA, in codes.

    ``steps`` bounds ``(x − x_s) + (y − y_s)``, a fragment's distance in pixels
    from its piece's start pixel (at most width + height − 2 of the frame).
    With ``F = color_dda_frac_bits``: the corner codes are rounded (≤ 1/2 of
    2**-F, kept by the convex combination inside the triangle), the start
    value is rounded (≤ 1/2), each of the ``steps`` gradient additions carries
    the gradient's rounding (≤ 1/2 each), and the final shift rounds by ≤ 1/2
    code; the clamps to [0, color_max] only move towards the exact value,
    which lies in that range. See docs/numerics.md, "Colour DDA".
    """
    if steps < 0:
        raise ValueError(f"steps must be >= 0, not {steps}")
    return 0.5 + 2.0 ** -cfg.color_dda_frac_bits * (1.0 + 0.5 * steps) + 1e-9
