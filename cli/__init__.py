"""gbump: generator, golden model and co-verification of the Gouraud bump-mapping engine.

The package maps the project's folders under one name: ``gbump.model`` (the
golden NumPy model, the specification), ``gbump.hdl`` (Amaranth RTL),
``gbump.testbench`` (drives the RTL with the model's streams) and this
package itself, the ``gbump`` command line.
"""

from gbump.model.config import EngineConfig

__all__ = ["EngineConfig"]
__version__ = "0.1.0"
