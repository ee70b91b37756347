"""The stream rules of ``amaranth.lib.stream`` as formal properties, written once.

A producer must not withdraw ``valid`` before ``ready`` and must keep the
payload stable while it waits. On a port the harness drives (an input of the
unit) the rule is assumed; on a port the unit drives it is asserted.
"""

from __future__ import annotations

from amaranth.hdl import Assert, Assume, Signal

__all__ = ["stream_rule"]


def stream_rule(m, port, kind, name: str):
    """Add the rule for stream interface ``port`` (valid, ready, payload) as ``kind``
    (``Assert`` or ``Assume``); return the ``transfer`` signal."""
    if kind not in (Assert, Assume):
        raise TypeError(f"kind must be Assert or Assume, not {kind!r}")
    payload = port.payload.as_value()
    waiting = Signal(name=f"{name}_waiting")
    held = Signal(len(payload), name=f"{name}_held")
    transfer = Signal(name=f"{name}_transfer")
    m.d.comb += transfer.eq(port.valid & port.ready)
    m.d.sync += [waiting.eq(port.valid & ~port.ready), held.eq(payload)]
    with m.If(waiting):
        m.d.comb += kind(port.valid, f"{name}: valid withdrawn before ready")
        m.d.comb += kind(payload == held, f"{name}: payload changed while stalled")
    return transfer
