"""The checks every RTL block makes on its configuration, written once."""

from __future__ import annotations

from gbump.model.config import EngineConfig

__all__ = ["rtl_config"]


def rtl_config(cfg, owner: str) -> EngineConfig:
    """Return ``cfg`` if the RTL can build it, else raise naming the reason.

    Every :class:`EngineConfig` elaborates, the interpolated half and light
    vectors (the paper's future work) included; anything else raises ``TypeError``.
    """
    if not isinstance(cfg, EngineConfig):
        raise TypeError(f"{owner} needs an EngineConfig, not {cfg!r}")
    return cfg
