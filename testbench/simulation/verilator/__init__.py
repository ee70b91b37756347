"""The Verilator engine: the generated Verilog and a C++ harness in one shared library.

:mod:`.build` compiles and caches the library per configuration;
:mod:`.engine` drives it through ctypes with whole packed streams.
"""
