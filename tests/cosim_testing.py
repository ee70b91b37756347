"""What the co-simulation tests share: the two configurations and one engine build each.

Verilator builds are cached on disk by configuration (``GBUMP_CACHE``), and
each test process loads an engine once, so the whole suite compiles at most
one library per configuration.
"""

from functools import cache

from gbump.model.config import EngineConfig
from gbump.testbench.simulation.verilator.engine import VerilatorEngine

DEFAULT = EngineConfig()
# The smallest engine: one light, diffuse only, bump normals sent directly, unperturbed skip.
MINIMAL = EngineConfig(n_lights=1, specular_unit=False, normal_source="direct", skip_unperturbed=True)
CONFIGS = {"default": DEFAULT, "minimal": MINIMAL}


@cache
def verilator(name: str) -> VerilatorEngine:
    return VerilatorEngine(CONFIGS[name])
