"""Formal proofs on the blending unit and the light-loop controller (SymbiYosys, z3).

Each harness in this package instantiates one unit of ``gbump.hdl``, leaves
its inputs free (constrained only by the stream rules a well-behaved
producer keeps) and asserts on its ports; :mod:`.run` turns a harness into
RTLIL and runs a bounded proof. ``docs/verification.md`` lists the
properties.
"""
