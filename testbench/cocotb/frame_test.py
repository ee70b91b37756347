"""The cocotb test that the ``icarus`` and ``cocotb-verilator`` engines run: one stream, results to a job folder.

The engine (:mod:`gbump.testbench.cocotb.engine`) writes ``job.pickle`` (the
``FragmentStream`` and the ``StallPattern``) into a folder it names in
``GBUMP_COCOTB_JOB``; this test runs :class:`~gbump.testbench.cocotb.bench.PipelineBench`
on it and writes ``colors.npy`` and ``result.json`` (cycles, counters,
seconds, or the protocol error) back.
"""

from __future__ import annotations

import json
import os
import pickle
from pathlib import Path

import cocotb
import numpy as np

from gbump.testbench.cocotb.bench import PipelineBench
from gbump.testbench.simulation.protocol import EngineError

JOB_VARIABLE = "GBUMP_COCOTB_JOB"


@cocotb.test()
async def stream_through_the_pipeline(dut):
    job = Path(os.environ[JOB_VARIABLE])
    stream, stalls = pickle.loads((job / "job.pickle").read_bytes())
    bench = PipelineBench(dut, stream, stalls)
    try:
        result = await bench.run()
    except EngineError as e:
        (job / "result.json").write_text(json.dumps({"error": str(e)}))
        raise
    np.save(job / "colors.npy", result.colors)
    (job / "result.json").write_text(json.dumps({"cycles": result.cycles, "counters": result.counters,
                                                 "seconds": result.seconds}))
