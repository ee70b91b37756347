"""A cocotb 2.x verification kit for the generated ``gbump_fragment_pipeline``, in any simulator cocotb runs.

- :mod:`.drivers`: ``FragmentDriver``, ``StateDriver``, ``TableLoader`` (power
  table and palette write ports) and ``ColorSink``, by the protocol of ``docs/rtl.md``;
- :mod:`.scoreboard`: ``ColorMonitor`` on ``color`` and ``Scoreboard``, fed by
  the golden model (``fragment_stage_fixed``), with the project's coverage bins;
- :mod:`.bench`: ``PipelineBench``, all of them for one fragment stream;
- :mod:`.engine`: the ``icarus`` and ``cocotb-verilator`` engines of ``gbump cosim``,
  through ``cocotb_tools.runner``.

``docs/verification.md`` ("The cocotb kit") shows a test of one's own with it.
"""
