"""The fixed fragment stage compiled: ``stage_kernel.c``, one fragment at a time.

``fragment_stage_compiled(stream, stats)`` returns exactly what
``fragment_stage_fixed(stream, stats)`` (the specification) returns. NumPy
spends its time in the specification's array passes, each a full pass over
a chunk through memory; the kernel keeps a fragment in registers
(``gbump bench fragment-stage`` times the stages side by side). It computes the
colours only: when event counts are asked for, and where no C compiler is
at hand, the NumPy fast stage (``fast_stage.py``) runs instead, with the
same result.

The kernel is built on first use by the system's C compiler and loaded with
ctypes (``gbump.model.compiled``).
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from gbump.model.compiled import Kernel
from gbump.model.config import EngineConfig
from gbump.model.spec.fast_stage import fragment_stage_fast
from gbump.model.spec.records import FragmentStream, check_stream

__all__ = ["fragment_stage_compiled", "kernel_available", "SOURCE"]

SOURCE = Path(__file__).with_name("stage_kernel.c")

# Each field the kernel reads and the type it reads it as (model/spec/record_fields.py).
_FRAGMENT_FIELDS = {"triangle": "i4", "gouraud": "u2", "texel": "u2", "normal": "i4", "index": "u2",
                    "bary": "u4", "diffuse_off": "u1", "specular_off": "u1"}
_TRIANGLE_FIELDS = {"enable": "u2", "power_table": "i4", "palette": "i4", "light": "i4", "light_vertex": "i4",
                    "half": "i4", "half_vertex": "i4", "diffuse_color": "u2", "specular_color": "u2"}

_CONFIG = ("n_lights", "diffuse", "specular", "palette_mode", "skip_unperturbed", "unit_switch", "order_dts",
           "normal_bits", "light_bits", "vector_bits", "normal_top", "interp_frac_bits",
           "diffuse_shift", "intensity_one", "dot_frac_bits", "entries", "weight_frac", "log_addressing",
           "mantissa_bits", "octaves", "near_shift", "mix_shift", "frac_bits", "color_max", "color_bits")
_I64 = ctypes.c_int64


class _Stage(ctypes.Structure):
    # The twin of `GbumpStage` in stage_kernel.c.
    _fields_ = ([(name, _I64) for name in _CONFIG]
                + [("n", _I64), ("frag_stride", _I64)] + [(f"at_{name}", _I64) for name in _FRAGMENT_FIELDS]
                + [("frags", ctypes.c_void_p)]
                + [("tri_stride", _I64)] + [(f"at_{name}", _I64) for name in _TRIANGLE_FIELDS]
                + [("tris", ctypes.c_void_p), ("palette_entries", _I64), ("palette", ctypes.c_void_p),
                   ("tables", ctypes.c_void_p), ("out", ctypes.c_void_p)])


_KERNEL = Kernel(SOURCE, "gbump_stage", _Stage)


def kernel_available() -> bool:
    """Whether the compiled kernel is built and loaded (a C compiler was found)."""
    return _KERNEL.entry() is not None


def _config_facts(cfg: EngineConfig) -> dict:
    f, w = cfg.intensity_frac_bits, cfg.power_weight_frac
    return {
        "n_lights": cfg.n_lights, "diffuse": cfg.diffuse_unit, "specular": cfg.specular_unit,
        "palette_mode": cfg.normal_source == "palette", "skip_unperturbed": cfg.skip_unperturbed,
        "unit_switch": cfg.unit_switch, "order_dts": cfg.pipeline_order == "diffuse-texture-specular",
        "normal_bits": cfg.normal_bits, "light_bits": cfg.light_bits, "vector_bits": cfg.vector_bits,
        "normal_top": cfg.normal_one - 1, "interp_frac_bits": cfg.interp_frac_bits,
        "diffuse_shift": cfg.dot_frac_bits_of("diffuse") - f, "intensity_one": cfg.intensity_one,
        "dot_frac_bits": cfg.dot_frac_bits, "entries": cfg.power_entries, "weight_frac": w,
        "log_addressing": cfg.power_addressing == "log", "mantissa_bits": cfg.power_mantissa_bits,
        "octaves": cfg.power_octaves, "near_shift": f - cfg.power_data_bits + 1,
        "mix_shift": cfg.power_data_bits - 1 + w - f, "frac_bits": f, "color_max": cfg.color_max,
        "color_bits": cfg.color_bits,
    }


def _offsets(records: np.ndarray, types: dict, kind: str) -> dict:
    """Byte offset of each field the kernel reads (-1 where absent), its type checked."""
    offsets = {}
    for name, code in types.items():
        field = records.dtype.fields.get(name)
        if field is None:
            offsets[f"at_{name}"] = -1
            continue
        base = field[0].base
        if base != np.dtype(code) or not base.isnative:
            raise TypeError(f"{kind} field {name!r} is {base}, the compiled stage reads {np.dtype(code)}")
        offsets[f"at_{name}"] = field[1]
    return offsets


def fragment_stage_compiled(stream: FragmentStream, stats: dict | None = None):
    """Colours (N, 3) uint16, equal bit for bit to ``fragment_stage_fixed(stream, stats)``."""
    entry = _KERNEL.entry() if stats is None else None
    if entry is None:
        return fragment_stage_fast(stream, stats)
    check_stream(stream)
    cfg, frags, tris = stream.cfg, stream.fragments, stream.triangles
    out = np.empty((len(frags), 3), dtype=np.uint16)
    if not len(frags):
        return out
    # The kernel reads the records where they lie, each `stride` bytes after the last.
    palette = np.zeros((1, 1, 3), np.int64) if stream.palette is None else np.asarray(stream.palette, np.int64)
    one_palette = palette.ndim == 2
    palette = np.ascontiguousarray(palette.reshape(-1, palette.shape[-2], 3))
    tables = np.ascontiguousarray(stream.power_tables, dtype=np.int64)
    if not tables.size:
        tables = np.zeros((1, 1), np.int64)
    fields = {**_config_facts(cfg), **_offsets(frags, _FRAGMENT_FIELDS, "fragment"),
              **_offsets(tris, _TRIANGLE_FIELDS, "bump state")}
    if one_palette:
        fields["at_palette"] = -1   # the specification reads the one palette whatever the field holds
    run = _Stage(n=len(frags), frag_stride=frags.strides[0], frags=frags.ctypes.data,
                 tri_stride=tris.strides[0], tris=tris.ctypes.data,
                 palette_entries=palette.shape[1], palette=palette.ctypes.data, tables=tables.ctypes.data,
                 out=out.ctypes.data, **{k: int(v) for k, v in fields.items()})
    entry(ctypes.byref(run))
    return out
