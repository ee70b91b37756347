"""What a gate count is: the cell weights, and the report of one synthesized design.

The weights are CMOS transistor counts, Yosys's own table (``kernel/cost.h``,
the one ``stat -tech cmos`` prints), and a NAND2 gate equivalent is four
transistors. ``docs/gates.md`` discusses how they compare with real cell
libraries.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from gbump.testbench.gates.yosys import SynthesisError

__all__ = [
    "CELL_TRANSISTORS", "GE_TRANSISTORS", "FLIP_FLOP", "PAPER_RANGE", "FLOW_VERSION",
    "Figure", "UnitFigure", "GateReport", "cell_ge",
]

CELL_TRANSISTORS = {
    "$_NOT_": 2, "$_NAND_": 4, "$_NOR_": 4,
    "$_AND_": 6, "$_OR_": 6, "$_ANDNOT_": 6, "$_ORNOT_": 6,
    "$_AOI3_": 6, "$_OAI3_": 6, "$_AOI4_": 8, "$_OAI4_": 8,
    "$_XOR_": 12, "$_XNOR_": 12, "$_MUX_": 12, "$_NMUX_": 10,
    "$_DFF_P_": 16,
}
GE_TRANSISTORS = 4
FLIP_FLOP = "$_DFF_P_"
NO_AREA = {"$scopeinfo"}  # debug-scope markers, not hardware
RAM_CELL = "$mem_v2"
PAPER_RANGE = (10_000, 25_000)  # section 4: "from 10,000 to 25,000 gate equivalents"

# Bump when the scripts or the weighing change, so that cached reports are not reused.
FLOW_VERSION = 2


@dataclass
class Figure:
    """Area of some logic: gate equivalents (flip-flops included), flip-flops, RAM bits."""

    ge: float = 0.0
    ff: int = 0
    ram_bits: int = 0

    def __add__(self, other):
        return Figure(self.ge + other.ge, self.ff + other.ff, self.ram_bits + other.ram_bits)


def cell_ge(cells_by_type: dict, submodules=()) -> Figure:
    """Gate equivalents and flip-flops of one module's mapped cells.

    RAM macros and instances of ``submodules`` add nothing here (they are
    counted apart). A cell type without a weight raises
    :class:`SynthesisError` rather than counting as nothing.
    """
    transistors, ff = 0, 0
    for cell, count in cells_by_type.items():
        if cell in CELL_TRANSISTORS:
            transistors += CELL_TRANSISTORS[cell] * count
            ff += count if cell == FLIP_FLOP else 0
        elif cell not in NO_AREA and cell != RAM_CELL and cell not in submodules:
            raise SynthesisError(f"mapped netlist holds cell type {cell!r}, which has no gate-equivalent weight")
    return Figure(ge=transistors / GE_TRANSISTORS, ff=ff)


@dataclass
class UnitFigure:
    """One unit instance of the ``units`` flows, or the pipeline glue.

    ``ram`` is its figure with memories as RAM macros (``units`` flow),
    ``logic`` with memories built from flip-flops and multiplexers
    (``units_logic`` flow); None when that flow did not run.
    """

    path: str
    cls: str
    unit: str
    ram: Figure | None = None
    logic: Figure | None = None


@dataclass
class GateReport:
    """The figures of one design; a figure is None when the flow that gives it did not run.

    Attributes
    ----------
    total : Figure
        ``flat`` flow, memories as RAM: the headline.
    cells : dict
        Its mapped cells by type, to weigh by another cell library.
    transistors : int
        Yosys's own transistor estimate of the same netlist (a cross-check of the weights).
    hierarchical, logic : Figure
        Sums of the ``units`` rows, memories as RAM and as logic.
    units : list of UnitFigure
        One row per unit instance, the top's own logic (the glue) last.
    memories : list of dict
        One per RAM: unit, path, width, depth, bits, read_ports, write_ports.
    ice40 : dict
        lut4, carry, ff, bram, and ``other`` cell counts of ``synth_ice40``.
    seconds : dict
        Wall time of each flow when it ran (a cache hit keeps the original times).
    """

    top: str
    rtl_digest: str
    yosys_version: str
    yosys_package: str
    flows: list
    total: Figure | None = None
    cells: dict = field(default_factory=dict)
    transistors: int | None = None
    hierarchical: Figure | None = None
    logic: Figure | None = None
    units: list = field(default_factory=list)
    memories: list = field(default_factory=list)
    ice40: dict | None = None
    seconds: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    flow_version: int = FLOW_VERSION
    config: dict | None = None
    config_digest: str | None = None
    cached: bool = False

    def by_unit(self) -> dict:
        """Unit label to ``(ram, logic)`` Figures summed over its instances, glue last."""
        out = {}
        for row in self.units:
            ram, logic = out.get(row.unit, (None, None))
            out[row.unit] = (_add(ram, row.ram), _add(logic, row.logic))
        return out

    def in_paper_range(self) -> bool:
        return PAPER_RANGE[0] <= self.total.ge <= PAPER_RANGE[1]

    def to_dict(self) -> dict:
        doc = asdict(self)
        doc.pop("cached")
        return doc

    @classmethod
    def from_dict(cls, doc: dict) -> "GateReport":
        doc = dict(doc)
        for name in ("total", "hierarchical", "logic"):
            doc[name] = _figure(doc[name])
        doc["units"] = [UnitFigure(**{**u, "ram": _figure(u["ram"]), "logic": _figure(u["logic"])})
                        for u in doc["units"]]
        return cls(**doc)


def _add(a, b):
    return b if a is None else a if b is None else a + b


def _figure(doc):
    return None if doc is None else Figure(**doc)
