"""Named engine configurations: points of the gates-against-error front worth a name.

Each preset is the fields it changes from :class:`EngineConfig`'s defaults,
so that a new field joins every preset at its default. ``docs/explore.md``
shows where each lies on the front (``gbump explore`` always evaluates
them); ``gbump config --show --preset NAME`` prints one in full.
"""

from __future__ import annotations

from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError

__all__ = ["PRESETS", "preset_config"]

PRESETS = {
    # The paper's lower figure: narrow widths, diffuse only, two light slots
    # (the built-in scenes have at most two bump lights).
    "paper-lean": {
        "n_lights": 2, "normal_bits": 6, "light_bits": 8, "intensity_frac_bits": 6,
        "color_bits": 6, "power_addr_bits": 4, "power_data_bits": 4, "specular_unit": False,
    },
    "default": {},
    # Wide direct normals and vectors, a large fine power table: the smallest error, at a price.
    "high-fidelity": {
        "normal_source": "direct", "normal_bits": 12, "vector_bits": 18, "light_bits": 18, "intensity_frac_bits": 14,
        "power_addr_bits": 10, "power_data_bits": 12,
    },
}


def preset_config(name: str) -> EngineConfig:
    """The configuration of preset ``name``; an unknown name raises :class:`ConfigError`."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; known presets: {', '.join(PRESETS)}")
    return EngineConfig(**PRESETS[name])
