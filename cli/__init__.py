"""gbump: generator, golden model and co-verification of the Gouraud bump-mapping engine.

The package maps the project's folders under one name: ``gbump.model`` (the
golden NumPy model, the specification), ``gbump.hdl`` (Amaranth RTL),
``gbump.testbench`` (drives the RTL with the model's streams) and this
package itself, the ``gbump`` command line.
"""

__all__ = ["EngineConfig"]
__version__ = "0.1.0"


def __getattr__(name):
    # Loaded when asked for: importing any part of the package (the command's first step among
    # them) does not load the model and NumPy with it.
    if name == "EngineConfig":
        from gbump.model.config import EngineConfig
        return EngineConfig
    raise AttributeError(f"module 'gbump' has no attribute {name!r}")
