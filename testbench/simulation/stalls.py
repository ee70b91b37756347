"""Seeded valid/ready stall patterns, identical in every simulation engine.

Whether the driver withholds ``valid`` or the sink withholds ``ready`` at
cycle c is a pure function of (seed, c): a splitmix64 hash compared against a
probability threshold. The Python simulator and the compiled Verilator
harness (``testbench/simulation/verilator/harness.cpp``) evaluate the same function, so
both engines see the same stalls cycle for cycle and report the same cycle
counts.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["StallPattern", "splitmix64"]

_MASK = (1 << 64) - 1
# Lanes keep the input and output patterns independent of each other.
INPUT_LANE, OUTPUT_LANE = 0x1, 0x2


def splitmix64(x: int) -> int:
    x = (x + 0x9E3779B97F4A7C15) & _MASK
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _MASK
    return x ^ (x >> 31)


@dataclass(frozen=True)
class StallPattern:
    """``probability`` of a stall per cycle on each side; 0 means never."""

    seed: int = 0
    input_probability: float = 0.0
    output_probability: float = 0.0

    @property
    def input_threshold(self) -> int:
        return _threshold(self.input_probability)

    @property
    def output_threshold(self) -> int:
        return _threshold(self.output_probability)

    def input_stalled(self, cycle: int) -> bool:
        """The driver withholds ``valid`` in this cycle."""
        return splitmix64(((self.seed << 8 | INPUT_LANE) << 40 ^ cycle) & _MASK) >> 11 < self.input_threshold

    def output_stalled(self, cycle: int) -> bool:
        """The sink withholds ``ready`` in this cycle."""
        return splitmix64(((self.seed << 8 | OUTPUT_LANE) << 40 ^ cycle) & _MASK) >> 11 < self.output_threshold


def _threshold(p: float) -> int:
    if not 0.0 <= p < 1.0:
        raise ValueError(f"stall probability must be in [0, 1), not {p}")
    return int(p * (1 << 53))
