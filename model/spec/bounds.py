"""Worst-case error of the fixed-point fragment stage against the float stage.

The derivation is in ``docs/numerics.md``; this module is its executable
form, so that tests, benchmarks and the documentation quote one number.
All bounds are in units of 1.0 unless a name ends in ``_lsb`` (output codes).

The inputs of the comparison: the float stage gets unit normals, unit L and
H, colours and k in [0, 1]; the fixed stage gets their quantizations
(``signed_code``/``unorm_code``) and the same Gouraud colour and texel codes.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from gbump.model.config import EngineConfig
from gbump.model.spec.fixedpoint import signed_scale
from gbump.model.spec.power_table import check_shininess
from gbump.model.spec.record_fields import interpolates

__all__ = ["StageBounds", "fragment_error_bound", "power_modulus", "dda_error_bound"]


@dataclass(frozen=True)
class StageBounds:
    normal: float        # |B_q - B|, vector norm
    vector: float        # |V_q - V| for L and H
    dot: float           # |B_q·V_q - B·V|
    diffuse: float       # |fd_q - fd|
    specular: float      # |fs_q - fs|
    diffuse_term: float  # one light's |fd_q k_q Ld_q - fd k Ld|
    specular_term: float
    lit: float           # diffuse sum on the Gouraud colour, after rounding (or both sums, classic order)
    textured: float      # after the texture modulation (paper order)
    output: float        # final colour
    output_lsb: float    # the same in output codes

    def as_dict(self):
        return asdict(self)


def power_modulus(shininess: float, delta: float) -> float:
    """``sup |u**s - v**s|`` over u, v in [0, 1] with ``|u - v| <= delta``."""
    s = check_shininess(shininess)
    delta = min(max(delta, 0.0), 1.0)
    if s == 0:
        return 0.0
    if s >= 1:
        return 1.0 - (1.0 - delta) ** s
    return delta ** s


def _sum_bound(intensity_errors, color_error):
    """Error of ``Σ_j I_j c_j`` (before saturation) with |ΔI_j| <= E_j, |Δc_j| <= e.

    A term's error is at most ``E_j c_j + e I_j`` (plus ``E_j e`` from using the
    quantized colour). Outside saturation ``Σ I_j c_j <= 1``; maximising the
    linear form under that constraint puts each term at a corner (c_j = 1 or
    I_j = 1), which gives ``Σ max(E_j, e) + max_j min(E_j, e)``. Saturation
    cannot add error, as ``min(·, 1)`` is 1-Lipschitz and both sides clamp.
    """
    if not intensity_errors:
        return 0.0
    return (sum(max(E, color_error) for E in intensity_errors)
            + max(min(E, color_error) for E in intensity_errors)
            + sum(E * color_error for E in intensity_errors))


def fragment_error_bound(cfg: EngineConfig, shininess: float, lights: int | None = None,
                         unit_k: bool = True) -> StageBounds:
    """The bound for ``lights`` enabled lights (default: every slot) at one shininess.

    ``unit_k``: every k is 0 or 1 (the paper's sample implementation), so the
    k modulation is exact; otherwise k's quantization and rounding are added.
    """
    n = cfg.n_lights if lights is None else lights
    f = cfg.intensity_frac_bits
    half_color = 0.5 / cfg.color_max
    # Each component rounds by at most half an LSB; ±1.0 are codes, so nothing
    # saturates for a unit vector.
    normal = math.sqrt(3.0) * 0.5 / signed_scale(cfg.normal_bits)
    vector = math.sqrt(3.0) * 0.5 / signed_scale(cfg.vector_bits)
    if interpolates(cfg):
        # Weights off by half an LSB each (the third takes up the other two's
        # error: 2 LSB in all) move a convex combination of unit vectors by at
        # most that much; the result then rounds by half an LSB per component.
        # Conservative for the vector that is not interpolated.
        vector += 2.0 ** -(cfg.interp_frac_bits - 1) + math.sqrt(3.0) * 0.5 / signed_scale(cfg.vector_bits)
    # ``dot_value``: the truncated series of 1/((1-a)(1-b)) and its two floors.
    a, b = 2.0 ** -(cfg.normal_bits - 1), 2.0 ** -(cfg.vector_bits - 1)
    rescale = (a * a + a * b + b * b) / ((1 - a) * (1 - b)) * (1 + normal) * (1 + vector) + 2.0 ** (1 - cfg.dot_frac_bits)
    dot = normal + vector + normal * vector + rescale
    round_f = 2.0 ** -(f + 1) if cfg.dot_frac_bits > f else 0.0
    diffuse = dot + round_f
    delta_addr = 0.5 / (cfg.power_entries - 1)
    # x**0 is the constant table 1.0, which every entry holds exactly.
    entry = 2.0 ** -cfg.power_data_bits if shininess != 0 else 0.0
    specular = entry + power_modulus(shininess, delta_addr + dot)
    k_error = 0.0 if unit_k else 2.0 ** -cfg.k_bits + 2.0 ** -(f + 1)
    diffuse_mod = diffuse + k_error if cfg.diffuse_unit else 0.0
    specular_mod = specular + k_error if cfg.specular_unit else 0.0
    diffuse_term = diffuse_mod + half_color if cfg.diffuse_unit else 0.0
    specular_term = specular_mod + half_color if cfg.specular_unit else 0.0
    diffuse_sum = _sum_bound([diffuse_mod] * n, half_color) if cfg.diffuse_unit else 0.0
    specular_sum = _sum_bound([specular_mod] * n, half_color) if cfg.specular_unit else 0.0
    if cfg.pipeline_order == "diffuse-texture-specular":
        lit = diffuse_sum + half_color
        textured = lit + half_color
        output = textured + (specular_sum + half_color if cfg.specular_unit else 0.0)
    else:
        both = ([diffuse_mod] * n if cfg.diffuse_unit else []) + ([specular_mod] * n if cfg.specular_unit else [])
        lit = _sum_bound(both, half_color) + half_color
        textured = lit + half_color
        output = textured
    return StageBounds(normal, vector, dot, diffuse, specular, diffuse_term, specular_term,
                       lit, textured, output, output * cfg.color_max)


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
