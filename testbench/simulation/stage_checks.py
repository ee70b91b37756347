"""Every stage function of the blending unit on the compiled simulator, against its namesake in the model.

Each :class:`StageCheck` names a function of ``hdl/stages.py``, its inputs
(width, signedness, the range the stage is specified on) and the model
function of ``model/spec/fragment.py`` (or ``fixedpoint.py``) it must equal.
:func:`stage_checks` lists them for a configuration, the power generator in
each of its forms (nearest and interpolating read, linear and log address).
:func:`run_checks` compiles every stage of a configuration into one circuit
(one Verilator build, ``verilator/circuit.py``) and drives each stage with

- every combination of its inputs, when they total :data:`EXHAUSTIVE_BITS`
  bits or fewer (a range counts as its bits: ⌈log2 of its size⌉);
- otherwise every combination of its inputs' corners (the ends of each
  range, 0 and ±1, and values beside them) and ``random`` random vectors.

The stimulus is NumPy arrays: one column per input, enumerated or drawn as
a whole, packed and evaluated in C++; the model evaluates the same columns.
``docs/verification.md`` ("Exhaustive stage checks") gives the figures.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from gbump.hdl import stages
from gbump.model.config import UNITS, VECTOR_OF, EngineConfig
from gbump.model.spec import fixedpoint
from gbump.model.spec import fragment as model

__all__ = ["EXHAUSTIVE_BITS", "RANDOM", "REDUCED", "Input", "StageCheck", "stage_checks", "run_checks",
           "stimulus"]

EXHAUSTIVE_BITS = 24
RANDOM = 10_000_000
CORNERS = 2_000_000

# A configuration reduced until most stages have 24 input bits or fewer, with every unit:
# the dot product of two 4-bit vectors has 24, the power generator 8 entries of 6 bits
# (4 octaves of log addressing), 4 weight bits; 4-bit colours.
REDUCED = EngineConfig(n_lights=2, normal_source="direct", normal_bits=4, vector_bits=4, light_bits=4, intensity_frac_bits=6,
                       power_addr_bits=3, power_data_bits=6, power_weight_bits=4, color_bits=4,
                       interp_frac_bits=8)


@dataclass(frozen=True)
class Input:
    """An input of ``width`` bits, specified on the codes ``lo`` .. ``hi`` (default: all of them)."""

    name: str
    width: int
    signed: bool = False
    lo: int | None = None
    hi: int | None = None

    @property
    def low(self) -> int:
        return (-(1 << (self.width - 1)) if self.signed else 0) if self.lo is None else self.lo

    @property
    def high(self) -> int:
        return (((1 << (self.width - 1)) if self.signed else (1 << self.width)) - 1) if self.hi is None else self.hi

    @property
    def size(self) -> int:
        return self.high - self.low + 1

    def corners(self, level: int) -> np.ndarray:
        """The range's ends and 0; from level 1 also ±1; from level 2 the codes beside the ends
        and the middle two."""
        lo, hi, mid = self.low, self.high, (self.low + self.high) // 2
        values = [{lo, hi, 0}, {1, -1}, {lo + 1, hi - 1, mid, mid + 1}]
        chosen = set().union(*values[:level + 1])
        return np.array(sorted(v for v in chosen if lo <= v <= hi), dtype=np.int64)


@dataclass(frozen=True)
class StageCheck:
    """``rtl(values) -> {output: Value}`` against ``model(columns) -> {output: array}`` on ``inputs``.

    ``constrain(columns)``, if given, maps drawn columns into the stage's domain
    (e.g. interpolation weights that sum to 1.0); such a stage is never enumerated.
    """

    name: str
    inputs: tuple
    rtl: object
    model: object
    constrain: object = None
    label: str = field(default="", compare=False)

    @property
    def bits(self) -> int:
        """The input bits: ⌈log2⌉ of the number of input combinations."""
        return sum(math.ceil(math.log2(i.size)) for i in self.inputs)

    @property
    def combinations(self) -> int:
        return math.prod(i.size for i in self.inputs)

    def exhaustive(self, limit: int = EXHAUSTIVE_BITS) -> bool:
        return self.constrain is None and self.bits <= limit


def _vector(prefix, bits, n=3):
    return tuple(Input(f"{prefix}{c}", bits, True) for c in range(n))


def stage_checks(cfg: EngineConfig) -> list[StageCheck]:
    """The stage functions of ``cfg``'s blending unit, the power generator in its four forms."""
    nb = cfg.normal_bits
    d, f, cb = cfg.power_data_bits, cfg.intensity_frac_bits, cfg.color_bits
    dots = {unit: (Input("dot", cfg.dot_bits_of(unit), True),) for unit in UNITS}
    dot = dots["specular"]
    n_in = _vector("n", nb)
    checks = []
    for unit in UNITS:
        # B·L at light_bits, B·H at vector_bits: the same functions at each unit's widths.
        v_in = _vector("v", cfg.vector_bits_of(VECTOR_OF[unit]))
        checks += [
            StageCheck("raw_dot", n_in + v_in,
                       lambda x: {"dot": stages.raw_dot([x["n0"], x["n1"], x["n2"]], [x["v0"], x["v1"], x["v2"]])},
                       lambda c: {"dot": model.raw_dot(_stack(c, "n"), _stack(c, "v"))}, label=unit),
            StageCheck("dot_value", dots[unit], lambda x, u=unit: {"P": stages.dot_value(cfg, x["dot"], u)},
                       lambda c, u=unit: {"P": model.dot_value(cfg, c["dot"], u)}, label=unit),
        ]
    checks.append(StageCheck("diffuse_intensity", dots["diffuse"],
                             lambda x: {"fd": stages.diffuse_intensity(cfg, x["dot"])},
                             lambda c: {"fd": model.diffuse_intensity(cfg, c["dot"])}))
    for addressing in ("linear", "log"):
        g = cfg.replace(power_addressing=addressing)
        checks.append(StageCheck("power_address", dot, lambda x, g=g: {"addr": stages.power_address(g, x["dot"])},
                                 lambda c, g=g: {"addr": model.power_address(g, c["dot"])}, label=addressing))
    log = cfg.replace(power_addressing="log")
    checks.append(StageCheck("log_position", (Input("y", cfg.dot_frac_bits + 1, lo=0, hi=1 << cfg.dot_frac_bits),),
                             lambda x: {"pos": stages.log_position(log, x["y"])},
                             lambda c: {"pos": model.log_position(log, c["y"])}))
    linear = cfg.replace(power_interp="linear")
    w = linear.power_weight_frac
    read = (Input("entry", d), Input("following", d), Input("weight", w))
    checks.append(StageCheck(
        "interpolate_power", read,
        lambda x: {"fs": stages.interpolate_power(linear, x["entry"], x["following"], x["weight"])},
        lambda c: {"fs": model.interpolate_power(linear, c["entry"], c["following"], c["weight"])}))
    checks.append(StageCheck(
        "specular_intensity", read,
        lambda x: {"fs": stages.specular_intensity(linear, x["entry"], x["following"], x["weight"])},
        lambda c: {"fs": _read(linear, c["entry"], c["following"], c["weight"])}, label="linear"))
    nearest = cfg.replace(power_interp="nearest")
    checks.append(StageCheck(
        "specular_intensity", read[:1], lambda x: {"fs": stages.specular_intensity(nearest, x["entry"])},
        lambda c: {"fs": _read(nearest, c["entry"], c["entry"], np.zeros_like(c["entry"]))}, label="nearest"))
    checks.append(StageCheck(
        "switch_off", (Input("i", cfg.intensity_bits), Input("off", 1)),
        lambda x: {"out": stages.switch_off(x["i"], x["off"])},
        lambda c: {"out": model.switch_off(c["i"], c["off"] == 1)}))
    checks.append(StageCheck(
        "mul_unorm", (Input("a", cb), Input("b", cb)), lambda x: {"p": stages.mul_unorm(x["a"], x["b"], cb)[:cb]},
        lambda c: {"p": fixedpoint.mul_unorm(c["a"], c["b"], cb)}))
    for order in ("diffuse-texture-specular", "texture-blend"):
        o = cfg.replace(pipeline_order=order, diffuse_unit=True, specular_unit=True)
        colours = (Input("g", cb, hi=o.color_max), Input("t", cb, hi=o.color_max),
                   Input("acc_d", o.accum_bits), Input("acc_s", o.accum_bits))
        checks.append(StageCheck(
            "combine_fixed", colours,
            lambda x, o=o: {"out": stages.final_colour(o, stages.lit_colour(o, x["g"], x["acc_d"], x["acc_s"]),
                                                        x["t"], x["acc_s"])},
            lambda c, o=o: {"out": model.combine_fixed(o, c["g"], c["t"], c["acc_d"], c["acc_s"])}, label=order))
    one = 1 << cfg.interp_frac_bits
    weights = tuple(Input(f"w{j}", cfg.interp_frac_bits + 1, lo=0, hi=one) for j in range(3))
    for vector in ("light", "half"):
        vb = cfg.vector_bits_of(vector)
        corners = tuple(Input(f"v{j}{c}", vb, True) for j in range(3) for c in range(3))
        checks.append(StageCheck(
            "interpolate_vector", corners + weights,
            lambda x, vb=vb: _components(vb, stages.interpolate_vector(
                cfg, [[x[f"v{j}{c}"] for c in range(3)] for j in range(3)], [x["w0"], x["w1"], x["w2"]])),
            lambda c: dict(zip(("x", "y", "z"), model.interpolate_vector(
                cfg, np.stack([np.stack([c[f"v{j}{k}"] for k in range(3)]) for j in range(3)]),
                np.stack([c["w0"], c["w1"], c["w2"]])))),
            constrain=lambda c: _convex(c, one), label=vector))
    return checks


def _stack(columns, prefix):
    return np.stack([columns[f"{prefix}{c}"] for c in range(3)], axis=1)


def _read(cfg, entry, following, weight):
    """The model's power-table read of a two-entry table (entry, following) at weight ``weight``."""
    tables = np.stack([entry, following], axis=1)
    return model.specular_intensity(cfg, tables, np.arange(len(entry)), np.asarray(weight, dtype=np.int64))


def _components(vb, packed):
    return {axis: packed[c * vb:(c + 1) * vb].as_signed() for c, axis in enumerate("xyz")}


def _convex(columns, one):
    """Weights summing to exactly ``one``: the third is what the first two leave."""
    w0 = columns["w0"]
    w1 = columns["w1"] % (one - w0 + 1)
    return {**columns, "w1": w1, "w2": one - w0 - w1}


def stimulus(check: StageCheck, random: int, rng, limit: int = EXHAUSTIVE_BITS, chunk: int = 1 << 21):
    """How ``check`` is driven (``exhaustive`` or ``corners + random``) and its input columns,
    ``chunk`` vectors at a time (a generator: the whole set of 2**24 would take gigabytes)."""
    if check.exhaustive(limit):
        return "exhaustive", _enumerated(check, chunk)
    return "corners + random", _cornered(check, random, rng, chunk)


def _enumerated(check, chunk):
    """Every combination: the mixed-radix digits of 0 .. combinations - 1."""
    for start in range(0, check.combinations, chunk):
        index = np.arange(start, min(start + chunk, check.combinations), dtype=np.int64)
        columns = {}
        for i in check.inputs:
            columns[i.name] = i.low + index % i.size
            index = index // i.size
        yield columns


def _cornered(check, random, rng, chunk):
    # The richest corners whose every combination stays within a few million vectors.
    level = next((k for k in (2, 1) if math.prod(len(i.corners(k)) for i in check.inputs) <= CORNERS), 0)
    grid = [i.corners(level) for i in check.inputs]
    corners = np.array(list(itertools.product(*grid)), dtype=np.int64).reshape(-1, len(grid))
    parts = [{i.name: corners[:, k] for k, i in enumerate(check.inputs)}]
    parts += ({i.name: rng.integers(i.low, i.high + 1, min(chunk, random - start)) for i in check.inputs}
              for start in range(0, random, chunk))
    for columns in parts:
        yield columns if check.constrain is None else check.constrain(columns)


@dataclass
class CheckResult:
    stage: str
    label: str
    bits: int
    how: str
    vectors: int
    mismatches: int
    seconds: float
    first: dict | None = None

    def row(self) -> dict:
        return {"stage": self.stage + (f" ({self.label})" if self.label else ""), "input_bits": self.bits,
                "how": self.how, "vectors": self.vectors, "mismatches": self.mismatches,
                "seconds": round(self.seconds, 2)}


def run_checks(cfg: EngineConfig, random: int = RANDOM, seed: int = 0, limit: int = EXHAUSTIVE_BITS,
               only=None, log=None) -> tuple[list[CheckResult], float]:
    """Every stage of ``cfg`` (``only``: a predicate on the checks to run) through one compiled
    circuit of them all; the results and the build's seconds (0 when cached). Stages wider
    than ``limit`` bits get their corners and ``random`` random vectors."""
    from gbump.testbench.simulation.verilator.circuit import Port, compile_circuit

    checks = stage_checks(cfg)
    ports = [Port(f"{k}_{i.name}", i.width, i.signed) for k, c in enumerate(checks) for i in c.inputs]

    def build(values):
        out = {}
        for k, c in enumerate(checks):
            for name, value in c.rtl({i.name: values[f"{k}_{i.name}"] for i in c.inputs}).items():
                out[f"{k}_{name}"] = value
        return out

    circuit = compile_circuit(ports, build, log)
    rng = np.random.default_rng(seed)
    results = []
    for k, c in enumerate(checks):
        if only is not None and not only(c):
            continue
        start = time.perf_counter()
        how, chunks = stimulus(c, random, rng, limit)
        vectors, mismatches, first = 0, 0, None
        for columns in chunks:
            got = circuit({f"{k}_{name}": v for name, v in columns.items()})
            expected = c.model(columns)
            bad = np.zeros(len(next(iter(columns.values()))), dtype=bool)
            for name, value in expected.items():
                bad |= got[f"{k}_{name}"] != np.asarray(value, dtype=np.int64)
            if first is None and bad.any():
                i = int(np.argmax(bad))
                first = {"inputs": {n: int(v[i]) for n, v in columns.items()},
                         "rtl": {n: int(got[f"{k}_{n}"][i]) for n in expected},
                         "model": {n: int(np.asarray(v)[i]) for n, v in expected.items()}}
            vectors += len(bad)
            mismatches += int(bad.sum())
        results.append(CheckResult(c.name, c.label, c.bits, how, vectors, mismatches,
                                   time.perf_counter() - start, first))
    return results, circuit.seconds
