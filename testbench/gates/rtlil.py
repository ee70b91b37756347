"""Elaboration of a component to RTLIL, keeping which class made each module.

The gate counter reports its figures per unit (blending unit, power table,
...). Amaranth names an RTLIL module after its place in the hierarchy
(``top.blend``), not after the class that elaborated it, so the class of each
module is recorded while elaborating, from the same design object that the
RTLIL is emitted from: the names cannot drift apart.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

from amaranth.back import rtlil
from amaranth.hdl import Fragment
from amaranth.hdl._ir import PortDirection
from amaranth.lib import wiring

__all__ = ["ElaboratedDesign", "elaborate"]


@dataclass(frozen=True)
class ElaboratedDesign:
    """A design ready for Yosys.

    Attributes
    ----------
    top : str
        Name of the top module.
    rtlil : str
        The RTLIL text (without source locations, so that its digest
        changes only when the circuit does).
    module_classes : dict of str to str
        RTLIL module name to the name of the class that elaborated it
        (the outermost one, when an elaboratable returns another).
    """

    top: str
    rtlil: str
    module_classes: dict

    @property
    def digest(self) -> str:
        return hashlib.sha256(self.rtlil.encode()).hexdigest()[:16]


def elaborate(component: wiring.Component, top: str = "top") -> ElaboratedDesign:
    """Elaborate ``component`` (its signature gives the ports) to RTLIL."""
    fragment = Fragment.get(component, None)
    design = fragment.prepare(ports=_ports(component), hierarchy=(top,))
    classes = {}
    for frag, info in design.fragments.items():
        if frag.origins:
            classes[".".join(info.name)] = type(frag.origins[0]).__name__
    text, _ = rtlil.convert_fragment(design, name=top, emit_src=False)
    return ElaboratedDesign(top=top, rtlil=text, module_classes=classes)


def _ports(component):
    # The port list amaranth.back.rtlil.convert derives from a signature; amaranth 0.5
    # has no public call that returns it together with the prepared design.
    ports = {}
    for path, member, value in component.signature.flatten(component):
        value = value.as_value() if hasattr(value, "as_value") else value
        direction = PortDirection.Input if member.flow == wiring.In else PortDirection.Output
        ports["__".join(map(str, path))] = (value, direction)
    return ports
