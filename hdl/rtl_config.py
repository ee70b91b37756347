"""The checks every RTL block makes on its configuration, written once."""

from __future__ import annotations

from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError

__all__ = ["rtl_config"]


def rtl_config(cfg, owner: str) -> EngineConfig:
    """Return ``cfg`` if the RTL can build it, else raise naming the reason.

    The RTL holds L_i and H_i per triangle (the paper's engine): interpolated
    vectors are a configuration the model knows but the RTL does not build.
    The error is a :class:`ConfigError`, hence a ``ValueError``, so that the
    command line reports it as one line.
    """
    if not isinstance(cfg, EngineConfig):
        raise TypeError(f"{owner} needs an EngineConfig, not {cfg!r}")
    for name in ("half_vector", "light_vector"):
        value = getattr(cfg, name)
        if value != "constant":
            raise ConfigError(f"EngineConfig.{name} must be 'constant' for the RTL, not {value!r}")
    return cfg
