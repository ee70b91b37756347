"""A combinational Amaranth circuit, compiled by Verilator into a function over NumPy arrays.

:func:`compile_circuit` elaborates ``build`` on named input ports, packs the
inputs into one port ``i`` and the outputs into one port ``o``, converts the
module to Verilog and compiles it with ``circuit.cpp`` into a shared library
(cached like the engine: ``build.compile_library``, under a digest of the
Verilog, the harness and the flags). Calling the result on int64 columns,
one per input, evaluates every vector in C++ and returns int64 columns, one
per output; Python only packs and unpacks whole arrays
(``model/spec/packing.py``).
"""

from __future__ import annotations

import ctypes
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from amaranth.back import verilog
from amaranth.hdl import Cat, Module, Signal, Value, signed, unsigned

from gbump.model.spec.packing import get_bits, put_bits, words_for

from gbump.testbench.simulation.verilator.build import CFLAGS, FLAGS, LDFLAGS, LIBRARY, cache_root, compile_library, \
    verilator_version

__all__ = ["Port", "CompiledCircuit", "compile_circuit"]

HARNESS = Path(__file__).with_name("circuit.cpp")
TOP = "gbump_circuit"
_CHUNK = 1 << 20   # vectors per call: keeps the packed words a few tens of MB
# A small circuit's build is mostly Verilator's runtime library; compiled without
# optimization it takes half the time, and the circuit's own code stays optimized.
_MAKE = ("-MAKEFLAGS", "OPT_FAST=-O1 OPT_SLOW=-O0 OPT_GLOBAL=-O0")


@dataclass(frozen=True)
class Port:
    """One named input or output of a circuit: ``width`` bits at bit ``offset`` of its port."""

    name: str
    width: int
    signed: bool = False
    offset: int = 0


def _placed(ports):
    """The ports one after another from bit 0, and their total width."""
    out, offset = [], 0
    for p in ports:
        out.append(Port(p.name, p.width, p.signed, offset))
        offset += p.width
    return out, offset


class CompiledCircuit:
    """The compiled circuit: ``circuit(columns)`` evaluates it on every row.

    ``columns`` maps input names to int64 arrays of one length (a missing
    input is 0); the result maps every output name to an int64 array.
    ``seconds`` is the build's time (0 when it came from the cache).
    """

    def __init__(self, inputs, outputs, library: Path, seconds: float):
        self.inputs, self.in_width = _placed(inputs)
        self.outputs, self.out_width = _placed(outputs)
        self.seconds = seconds
        self._lib = ctypes.CDLL(str(library))
        self._lib.circuit_eval.argtypes = [ctypes.c_uint64, ctypes.POINTER(ctypes.c_uint32),
                                           ctypes.POINTER(ctypes.c_uint32)]
        self._lib.circuit_eval.restype = None
        layout = (ctypes.c_uint64 * 2)()
        self._lib.circuit_layout(layout)
        expected = [words_for(self.in_width), words_for(self.out_width)]
        if list(layout) != expected:
            raise RuntimeError(f"{library}: built for {list(layout)} words, the ports need {expected}")

    def __call__(self, columns: dict) -> dict:
        count = len(next(iter(columns.values())))
        unknown = set(columns) - {p.name for p in self.inputs}
        if unknown:
            raise KeyError(f"the circuit has no inputs {sorted(unknown)}")
        out = {p.name: np.empty(count, dtype=np.int64) for p in self.outputs}
        for start in range(0, count, _CHUNK):
            part = slice(start, min(start + _CHUNK, count))
            words = np.zeros((part.stop - part.start, words_for(self.in_width)), dtype=np.uint64)
            for p in self.inputs:
                if p.name in columns:
                    put_bits(words, np.asarray(columns[p.name])[part], p.offset, p.width)
            words_in = np.ascontiguousarray(words, dtype=np.uint32)
            words_out = np.zeros((len(words_in), words_for(self.out_width)), dtype=np.uint32)
            self._lib.circuit_eval(len(words_in), words_in.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)),
                                   words_out.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)))
            for p in self.outputs:
                out[p.name][part] = get_bits(words_out, p.offset, p.width, p.signed)
        return out


def _module(inputs, build):
    """The circuit as one module with the input bus ``i`` and the output bus ``o``, and its output ports."""
    m = Module()
    placed, in_width = _placed(inputs)
    bus_in = Signal(in_width, name="i")
    values = {}
    for p in placed:
        sig = Signal(signed(p.width) if p.signed else unsigned(p.width), name=f"in_{p.name}")
        m.d.comb += sig.eq(bus_in[p.offset:p.offset + p.width])
        values[p.name] = sig
    results = {name: Value.cast(v) for name, v in build(values).items()}
    outputs = [Port(name, len(v), v.shape().signed) for name, v in results.items()]
    bus_out = Signal(sum(p.width for p in outputs), name="o")
    m.d.comb += bus_out.eq(Cat(*results.values()))
    return m, bus_in, bus_out, outputs


def compile_circuit(inputs, build, log=None) -> CompiledCircuit:
    """Compile ``build(values) -> {name: Value}`` on the input :class:`Port` list ``inputs``."""
    m, bus_in, bus_out, outputs = _module(inputs, build)
    text = verilog.convert(m, name=TOP, ports=[bus_in, bus_out]).encode()
    header = (f"#include \"V{TOP}.h\"\n#define CIRCUIT_TOP V{TOP}\n"
              f"#define CIRCUIT_IN_WORDS {words_for(len(bus_in))}\n"
              f"#define CIRCUIT_OUT_WORDS {words_for(len(bus_out))}\n").encode()
    files = {f"{TOP}.v": text, "circuit_ports.h": header, "circuit.cpp": HARNESS.read_bytes()}
    digest = hashlib.sha256()
    for part in (*files.values(), " ".join(FLAGS + (CFLAGS, LDFLAGS) + _MAKE).encode()):
        digest.update(hashlib.sha256(part).digest())
    directory = cache_root() / f"circuit-{digest.hexdigest()[:16]}-{verilator_version()}"
    seconds, cached = compile_library(directory, files, TOP, {"circuit": TOP},
                                      f"gbump: compiling a circuit with Verilator (once; cached in {directory})", log,
                                      _MAKE)
    return CompiledCircuit(inputs, outputs, directory / LIBRARY, 0.0 if cached else seconds)
