"""The bound of ``fixed`` against ``float`` on whole frames.

Both renderings share coverage, depth, bump states and normals; the fixed one
differs by the fragment stage's quantizations (``fragment_error_bound``, for
identical Gouraud and texel codes), by the colour DDA (``dda_error_bound``)
and by the texel's quantization. The final colour is 1-Lipschitz in the
Gouraud colour (``min(g + d, 1)·T + s`` with ``T ≤ 1``) and in the texel
(``lit ≤ 1``), so the three add up.
"""

from __future__ import annotations

from gbump.model.spec.bound_cache import stage_bounds
from gbump.model.spec.bounds import dda_error_bound
from gbump.model.config import EngineConfig

__all__ = ["frame_error_bound", "shininess_warning", "WARN_LSB"]

# An output bound above this many codes is worth a warning: the configuration
# cannot represent the material's highlight (docs/numerics.md).
WARN_LSB = 16.0


def frame_error_bound(cfg: EngineConfig, scene, steps: int) -> float:
    """Largest |fixed code − float colour · color_max| any pixel of the frame may show."""
    lights = len(scene.bump_lights)
    stage = max(stage_bounds(cfg, obj.material.shininess, lights).output_lsb
                for obj in scene.objects)
    textured = any(obj.material.texture is not None for obj in scene.objects)
    return stage + dda_error_bound(cfg, steps) + (0.5 if textured else 0.0)


def shininess_warning(cfg: EngineConfig, scene) -> str | None:
    """One line naming the object whose material's shininess puts the output bound above
    :data:`WARN_LSB`, and the bound (the worst such object), or None."""
    lights = len(scene.bump_lights)
    if not lights or not cfg.specular_unit:
        return None
    bounds = [(stage_bounds(cfg, obj.material.shininess, min(lights, cfg.n_lights)).output_lsb, obj)
              for obj in scene.objects]
    bound, obj = max(bounds, key=lambda pair: pair[0], default=(0.0, None))
    if bound <= WARN_LSB:
        return None
    return (f"{obj.key}: material shininess {obj.material.shininess:g} puts the output bound against float at "
            f"{bound:.1f} LSB ({lights} light{'s' * (lights != 1)}), above {WARN_LSB:g}: the power table cannot "
            f"represent this highlight (docs/numerics.md)")
