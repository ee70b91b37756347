"""Constructor errors of the RTL blocks and the pysim engine, with their messages."""

import gc

import pytest

from gbump.hdl.blend import BlendingUnit
from gbump.hdl.light_loop import LightLoop
from gbump.hdl.palette import BumpPalette
from gbump.hdl.power_table import PowerTable
from gbump.hdl.top import FragmentPipeline
from gbump.model.config import EngineConfig
from gbump.testbench.simulation import pysim
from gbump.testbench.simulation.pysim import PysimEngine

from hdl_testing import SMALL, code_stream

# A block whose constructor raises was allocated first, and Amaranth warns that it went unused.
pytestmark = pytest.mark.filterwarnings("ignore:.*created but never used")


@pytest.fixture(autouse=True)
def _collected():
    """Each test's unused blocks collected while its filter holds, not in a later test's."""
    yield
    gc.collect()

BLOCKS = [FragmentPipeline, LightLoop, BlendingUnit, PowerTable, BumpPalette]


@pytest.mark.parametrize("block", BLOCKS, ids=lambda b: b.__name__)
def test_a_configuration_must_be_an_engine_config(block):
    with pytest.raises(TypeError, match=rf"^{block.__name__} needs an EngineConfig, not \{{'n_lights': 4\}}$"):
        block({"n_lights": 4})


def test_the_palette_needs_palette_mode():
    with pytest.raises(ValueError, match=r"^BumpPalette needs EngineConfig.normal_source = 'palette', not 'direct'$"):
        BumpPalette(EngineConfig(normal_source="direct"))


def test_the_power_table_needs_the_specular_unit():
    with pytest.raises(ValueError, match=r"^PowerTable needs EngineConfig.specular_unit = True"):
        PowerTable(EngineConfig(specular_unit=False))


def test_the_engine_checks_its_arguments():
    with pytest.raises(TypeError, match=r"^PysimEngine needs an EngineConfig, not 'default'$"):
        PysimEngine("default")
    stream = code_stream(SMALL, seed=1, triangles=1, per_triangle=1)
    with pytest.raises(ValueError, match=r"stall probability must be in \[0, 1\), not 1.5"):
        pysim.run(stream, stall_prob=1.5)
    with pytest.raises(ValueError, match="configuration is not the engine's"):
        PysimEngine(SMALL.replace(n_lights=2)).run(stream)
