"""The fragment stage: the blending of bump colour onto the Gouraud colour.

``fragment_stage_fixed`` is the specification of the RTL, bit for bit;
``fragment_stage_float`` is the same algorithm in float64. Both follow the
paper's equation

    C = (C_g + Σ fd_i k_i Ld_i) · T + Σ fs_i k_i Ls_i      (diffuse-texture-specular)
    C = (C_g + Σ (fd_i + fs_i) k_i Lc_i) · T               (texture-blend, classic)

with ``fd_i = max(B·L_i, 0)`` and ``fs_i = max(B·H_i, 0)^s``. The spot/attenuation
factor k_i is constant over a triangle, so the host folds it into the slot's
colours: the bump state's ``diffuse_color`` is ``k_i Ld_i``, its ``specular_color``
``k_i Ls_i``, and the stage has no k. Every stage is a small function over
whole arrays; the only Python loop runs over the light slots (at most 8),
never over fragments. ``docs/numerics.md`` gives the format
of every value and the error each stage adds.
"""

from __future__ import annotations

import numpy as np

from gbump.model.values import holder
from gbump.model.config import UNITS, VECTOR_OF, EngineConfig
from gbump.model.spec.fixedpoint import mul_unorm, round_shift
from gbump.model.spec.records import FloatFragmentStream, FragmentStream, check_stream

__all__ = [
    "fragment_stage_fixed", "fragment_stage_float", "fetch_normals", "raw_dot",
    "diffuse_intensity", "power_address", "log_position", "specular_intensity", "interpolate_power",
    "combine_fixed", "unperturbed_mask", "switched_off", "every_unit_off", "passes_unlit", "switch_off",
    "dot_value", "enabled_slots", "light_enables", "interpolate_vector",
    "slot_vector", "per_light_fields", "StageInputs", "stage_inputs", "StageProbe", "run_fixed_stage", "STAT_NAMES",
    "SWITCH_STAT_NAMES",
]

# Counters of the events the fixed stage can report (coverage for the testbenches).
STAT_NAMES = (
    "fragments", "skipped_unperturbed", "diffuse_clamp_zero", "diffuse_clamp_one",
    "specular_clamp_zero", "power_addr_clamp", "diffuse_saturate",
    "final_saturate",
)
# With ``unit_switch``, also: fragments that switch the diffuse, the specular, every unit off.
SWITCH_STAT_NAMES = ("diffuse_switched_off", "specular_switched_off", "units_switched_off")

_CHUNK = 1 << 15  # fragments per pass: keeps the temporaries (8 bytes a fragment each) in the caches



# --- stages, fixed point --------------------------------------------------------------------

def fetch_normals(cfg: EngineConfig, fragments, palette, palette_of=None):
    """Bump normal codes (N, 3): the palette entry or the fragment's own normal.

    ``palette`` is one (entries, 3) palette or several (P, entries, 3), of which
    ``palette_of`` (N,) selects one per fragment.
    """
    if cfg.normal_source == "palette":
        palette = np.asarray(palette, dtype=np.int64)
        index = fragments["index"].astype(np.intp)
        if palette.ndim == 2:
            return palette[index]
        return palette[np.zeros(len(index), np.intp) if palette_of is None else palette_of, index]
    return fragments["normal"].astype(np.int64)


def unperturbed_mask(cfg: EngineConfig, normals):
    """Fragments whose normal is the unperturbed (0, 0, 1) code."""
    top = cfg.normal_one - 1
    return (normals[:, 0] == 0) & (normals[:, 1] == 0) & (normals[:, 2] == top)


def switched_off(cfg: EngineConfig, fragments, unit: str):
    """(N,) the fragments whose colour fragment turns ``unit`` off (none without ``unit_switch``)."""
    name = f"{unit}_off"
    if name not in fragments.dtype.names:
        return np.zeros(len(fragments), bool)
    return fragments[name] != 0


def every_unit_off(cfg: EngineConfig, fragments):
    """(N,) the fragments that switch off every unit the engine has (none without ``unit_switch``)."""
    every = np.full(len(fragments), cfg.unit_switch)
    for unit in cfg.units:
        every &= switched_off(cfg, fragments, unit)
    return every


def passes_unlit(cfg: EngineConfig, fragments, normals):
    """(N,) the fragments the light loop passes in one cycle without a light: those
    ``skip_unperturbed`` leaves unblended (``normals``, the (N, 3) normal codes, needed
    only with it), and those that switch every unit off."""
    skip = every_unit_off(cfg, fragments)
    if cfg.skip_unperturbed:
        skip |= unperturbed_mask(cfg, normals)
    return skip


def switch_off(intensity, off):
    """The unit's intensity, 0 where the fragment turns the unit off: its term is 0."""
    return np.where(off, 0, intensity)


def raw_dot(normals, vectors):
    """The exact product sum of the codes, per fragment (N, 3); ``dot_value`` scales it."""
    return _dot3(normals.T, vectors.T)


def _dot3(a, b):
    """The same on component-major (3, N) arrays, the layout the whole stage uses inside."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def dot_value(cfg: EngineConfig, dot, unit: str):
    """The unit's raw dot product rescaled to ``dot_frac_bits_of(unit)`` fraction bits of 1.0.

    Codes carry 1.0 as ``2**(bits-1) - 1``, so the product of two codes is
    ``B·V · (2**(nb-1) - 1)(2**(vb-1) - 1)``, vb the width of the unit's
    vector (L: ``light_bits``, H: ``vector_bits``); multiplying by
    ``1 + 2**-(nb-1) + 2**-(vb-1)`` (two shifted adds, arithmetic shifts)
    turns that into ``B·V · 2**(nb+vb-2)`` up to a relative
    ``2**-2(nb-1) + 2**-(nb+vb-2) + 2**-2(vb-1)``, always from below. The
    sign is kept, so the clamps at 0 see the raw product's sign.
    """
    vb = cfg.vector_bits_of(VECTOR_OF[unit])
    return dot + (dot >> (cfg.normal_bits - 1)) + (dot >> (vb - 1))


def diffuse_intensity(cfg: EngineConfig, dot, counted=None, stats=None):
    """``fd = min(round(max(B·L, 0)), 1.0)`` in U1.f, from the raw dot product.

    ``counted`` masks the fragments whose clamp events go into ``stats``.
    """
    fd = round_shift(np.maximum(dot_value(cfg, dot, "diffuse"), 0),
                     cfg.dot_frac_bits_of("diffuse") - cfg.intensity_frac_bits)
    if stats is not None:
        _count(stats, "diffuse_clamp_zero", counted & (dot < 0))
        _count(stats, "diffuse_clamp_one", counted & (fd > cfg.intensity_one))
    return np.minimum(fd, cfg.intensity_one)


def power_address(cfg: EngineConfig, dot, counted=None, stats=None):
    """Power-table address with ``power_weight_frac`` (w) fraction bits, from the raw dot product.

    ``linear``: ``round(max(B·H, 0) · (2**a - 1) · 2**w)``. ``log``: the same
    rounding of the position of y = 1 - min(B·H, 1) on the octave scale of
    ``power_samples`` (:func:`log_position`). Either saturates at the last
    entry, weight 0. With ``power_interp = "nearest"`` w is 0: the nearest entry.
    """
    w = cfg.power_weight_frac
    last = (cfg.power_entries - 1) << w
    x = np.maximum(dot_value(cfg, dot, "specular"), 0)
    if cfg.power_addressing == "linear":
        addr = round_shift(x * (cfg.power_entries - 1), cfg.dot_frac_bits - w)
    else:
        addr = log_position(cfg, (1 << cfg.dot_frac_bits) - np.minimum(x, 1 << cfg.dot_frac_bits))
    if stats is not None:
        _count(stats, "specular_clamp_zero", counted & (dot < 0))
        _count(stats, "power_addr_clamp", counted & (addr > last))
    return np.minimum(addr, last)


def _shift(value, shift):
    """``value >> shift``, a left shift for a negative ``shift`` (exact)."""
    return value >> shift if shift >= 0 else value << -shift


def log_position(cfg: EngineConfig, y):
    """``round(A(y) · 2**w)``, A the octave-scale address of y in [0, 1] (F fraction bits).

    The leading one of y picks the octave e (the K - 1 lowest octaves share
    e = 0, linear in y, as a float's denormals do), the bits below it the
    step and the weight; one rounding adder. Continuous in y: a step that
    rounds up lands on the next octave's first entry. y = 1 gives 2**a,
    beyond the last entry (the caller saturates).
    """
    F, m, w = cfg.dot_frac_bits, cfg.power_mantissa_bits, cfg.power_weight_frac
    base = F - cfg.power_octaves + 1          # y below 2**base is the lowest octave
    y = np.asarray(y, dtype=np.int64)
    octave = np.zeros_like(y)
    below = _shift(y, base - m - w - 1)       # twice the position, one bit beyond the weight
    for e in range(1, cfg.power_octaves + 1):
        lead = base + e - 1
        top = y >= (1 << lead)
        octave = np.where(top, e, octave)
        below = np.where(top, _shift(y - (1 << lead), lead - m - w - 1), below)
    return ((octave << (m + w + 1)) + below + 1) >> 1


def specular_intensity(cfg: EngineConfig, tables, table_of, addr):
    """``fs`` in U1.f: power table ``table_of`` (U1.(d-1)) read at ``addr``.

    Nearest: the entry, widened without loss. Linear: :func:`interpolate_power`
    between entries j and j + 1, j the address's integer part (at the last
    entry the weight is 0, so the second entry does not matter).
    """
    tables = np.asarray(tables, dtype=np.int64)
    w = cfg.power_weight_frac
    if w == 0:
        return tables[table_of, addr] << (cfg.intensity_frac_bits - cfg.power_data_bits + 1)
    j = addr >> w
    entry, following = tables[table_of, j], tables[table_of, np.minimum(j + 1, cfg.power_entries - 1)]
    return interpolate_power(cfg, entry, following, addr & ((1 << w) - 1))


def interpolate_power(cfg: EngineConfig, entry, following, weight):
    """``round(entry + weight · (following - entry))`` in U1.f: one subtractor, one multiply.

    ``weight`` has w fraction bits; the convex combination of two entries is
    non-negative, so rounding half up is one adder (or a left shift when
    d - 1 + w <= f).
    """
    entry, following = np.asarray(entry, dtype=np.int64), np.asarray(following, dtype=np.int64)
    w = cfg.power_weight_frac
    mixed = (entry << w) + np.asarray(weight, dtype=np.int64) * (following - entry)
    return round_shift(mixed, cfg.power_data_bits - 1 + w - cfg.intensity_frac_bits)


def combine_fixed(cfg: EngineConfig, gouraud, texel, acc_d, acc_s, stats=None):
    """The blend of both sums with the Gouraud colour and the texel, with final saturation."""
    f, cmax, cb = cfg.intensity_frac_bits, cfg.color_max, cfg.color_bits
    g = gouraud.astype(np.int64)
    t = texel.astype(np.int64)
    if cfg.pipeline_order == "diffuse-texture-specular":
        lit = round_shift((g << f) + acc_d, f)
        _count(stats, "diffuse_saturate", lit > cmax)
        lit = np.minimum(lit, cmax)
        textured = mul_unorm(lit, t, cb)
        out = round_shift((textured << f) + acc_s, f)
    else:
        lit = round_shift((g << f) + acc_d + acc_s, f)
        _count(stats, "diffuse_saturate", lit > cmax)
        out = mul_unorm(np.minimum(lit, cmax), t, cb)
    _count(stats, "final_saturate", out > cmax)
    return np.minimum(out, cmax)


def _count(stats, name, mask):
    if stats is not None:
        stats[name] = stats.get(name, 0) + int(np.count_nonzero(mask))


# --- the whole stage -------------------------------------------------------------------------

def enabled_slots(cfg: EngineConfig, enable_bits):
    """(N, n) booleans: bit i of each ``enable`` field, light slot i enabled."""
    return ((np.asarray(enable_bits, dtype=np.int64)[:, None] >> np.arange(cfg.n_lights)) & 1) == 1


def light_enables(cfg: EngineConfig, enable_bits, skip):
    """(N, n) booleans: slot i enabled for the fragment's triangle and the fragment not skipped."""
    return enabled_slots(cfg, enable_bits) & ~skip[:, None]


def per_light_fields(triangles, n):
    """Contiguous int64 copies of the (few) triangle fields, split per light slot and
    component-major (3, T): ``np.take`` from them is several times faster than
    fancy indexing into the structured array's strided views."""
    names = triangles.dtype.names
    tri = {name: np.ascontiguousarray(triangles[name], dtype=np.int64) for name in ("enable", "power_table", "palette")}
    for name in ("light", "half", "diffuse_color", "specular_color"):
        if name in names:
            tri[name] = [np.ascontiguousarray(triangles[name][:, i, :].T, dtype=np.int64) for i in range(n)]
    for name in ("light_vertex", "half_vertex"):
        if name in names:
            # (3 vertices, 3 components, T) per light.
            tri[name] = [np.ascontiguousarray(triangles[name][:, i].transpose(1, 2, 0), dtype=np.int64)
                         for i in range(n)]
    return tri


def interpolate_vector(cfg: EngineConfig, vertex_vectors, bary):
    """``round(Σ_j w_j V_j)`` per component (round half up, an arithmetic shift).

    ``vertex_vectors`` (3 vertices, 3, N) codes, ``bary`` (3, N) weights summing
    to 2**interp_frac_bits: a convex combination, so the result stays inside
    the codes' range and needs no saturation.
    """
    acc = (vertex_vectors[0] * bary[0] + vertex_vectors[1] * bary[1] + vertex_vectors[2] * bary[2])
    return (acc + (1 << (cfg.interp_frac_bits - 1))) >> cfg.interp_frac_bits


def slot_vector(cfg: EngineConfig, tri, name, i, t, bary):
    """Light slot i's L or H (3, N) for fragments of triangles ``t``: the triangle's, or
    interpolated by the fragments' ``bary`` weights."""
    if bary is not None and name + "_vertex" in tri:
        return interpolate_vector(cfg, tri[name + "_vertex"][i].take(t, axis=2), bary)
    return tri[name][i].take(t, axis=1)


@holder
class StageInputs:
    """What the light slots of one chunk of fragments read, each built once.

    ``tri`` are the per-light triangle fields (:func:`per_light_fields`) and
    ``tables`` the power tables, both once per stream; per fragment of the
    chunk: ``t`` its triangle, ``normals`` (3, N) its bump normal codes,
    ``skip`` whether the light loop passes it unlit (:func:`passes_unlit`),
    ``unperturbed`` whether ``skip_unperturbed`` is why,
    ``enabled`` (N, n) its light slots that blend, ``table_of`` its power
    table, ``bary`` (3, N) its weights (None without interpolated vectors),
    ``off`` per unit whether its colour fragment turns the unit off (None:
    never, without ``unit_switch``).
    """

    cfg: EngineConfig
    tri: dict
    tables: np.ndarray
    t: np.ndarray
    normals: np.ndarray
    skip: np.ndarray
    unperturbed: np.ndarray
    enabled: np.ndarray
    table_of: np.ndarray
    bary: np.ndarray | None
    off: dict


def stage_inputs(stream: FragmentStream, tri: dict, tables, frags) -> StageInputs:
    """:class:`StageInputs` of the fragments ``frags`` of ``stream``."""
    cfg = stream.cfg
    t = frags["triangle"].astype(np.intp)
    palette_of = tri["palette"].take(t) if cfg.normal_source == "palette" else None
    normals = fetch_normals(cfg, frags, stream.palette, palette_of)
    unperturbed = unperturbed_mask(cfg, normals) if cfg.skip_unperturbed else np.zeros(len(frags), bool)
    skip = unperturbed | every_unit_off(cfg, frags) if cfg.unit_switch else unperturbed
    bary = np.ascontiguousarray(frags["bary"].T, dtype=np.int64) if "bary" in frags.dtype.names else None
    off = {unit: switched_off(cfg, frags, unit) if cfg.unit_switch else None for unit in UNITS}
    return StageInputs(cfg, tri, tables, t, np.ascontiguousarray(normals.T), skip, unperturbed,
                       light_enables(cfg, tri["enable"].take(t), skip), tri["power_table"].take(t), bary, off)


class StageProbe:
    """What the driver shows of the stage, for checks that watch it run (width audit, coverage).

    :meth:`chunk` receives each chunk's :class:`StageInputs` and fragments;
    :meth:`see` each named signal (names as in ``docs/numerics.md``) of
    every light slot, ``where`` masking the fragments (last axis) that
    slot evaluates. This one watches nothing.
    """

    def chunk(self, inputs: StageInputs, frags):
        pass

    def see(self, name: str, values, where=None):
        pass


def run_fixed_stage(stream: FragmentStream, evaluate_slot, stats: dict | None = None,
                    probe: StageProbe | None = None):
    """The one driver of the fixed stage: colours (N, 3) uint16 of every fragment of ``stream``.

    Per chunk of fragments it builds the :class:`StageInputs`, lets
    ``evaluate_slot(inputs, i, acc_d, acc_s, stats, probe)`` add light slot
    i's diffuse and specular terms to the (3, N) sums, and blends. ``stats``,
    if given, receives the event counts (:data:`STAT_NAMES`),
    ``lights_enabled``, a histogram of enabled light slots per fragment, and
    ``slots_enabled``, the fragments each light slot blends.
    """
    check_stream(stream)
    cfg, frags = stream.cfg, stream.fragments
    probe = probe or _NO_PROBE
    out = np.empty((len(frags), 3), dtype=np.uint16)
    if stats is not None:
        for name in STAT_NAMES + (SWITCH_STAT_NAMES if cfg.unit_switch else ()):
            stats.setdefault(name, 0)
        stats.setdefault("lights_enabled", [0] * (cfg.n_lights + 1))
        stats.setdefault("slots_enabled", [0] * cfg.n_lights)
    tri = per_light_fields(stream.triangles, cfg.n_lights)
    tables = np.asarray(stream.power_tables, dtype=np.int64)
    for start in range(0, len(frags), _CHUNK):
        part = frags[start:start + _CHUNK]
        inputs = stage_inputs(stream, tri, tables, part)
        probe.chunk(inputs, part)
        acc_d = np.zeros((3, len(part)), dtype=np.int64)
        acc_s = np.zeros((3, len(part)), dtype=np.int64)
        for i in range(cfg.n_lights):
            evaluate_slot(inputs, i, acc_d, acc_s, stats, probe)
        probe.see("acc_d", acc_d)
        probe.see("acc_s", acc_s)
        if stats is not None:
            stats["fragments"] += len(part)
            stats["skipped_unperturbed"] += int(np.count_nonzero(inputs.unperturbed))
            if cfg.unit_switch:
                for unit in UNITS:
                    if inputs.off[unit].any():
                        stats[f"{unit}_switched_off"] += int(np.count_nonzero(inputs.off[unit]))
                stats["units_switched_off"] += int(np.count_nonzero(every_unit_off(cfg, part)))
            hist = np.bincount(inputs.enabled.sum(axis=1), minlength=cfg.n_lights + 1)
            stats["lights_enabled"] = [a + int(b) for a, b in zip(stats["lights_enabled"], hist)]
            slots = inputs.enabled.sum(axis=0)
            stats["slots_enabled"] = [a + int(b) for a, b in zip(stats["slots_enabled"], slots)]
        out[start:start + len(part)] = combine_fixed(cfg, part["gouraud"].T, part["texel"].T, acc_d, acc_s, stats).T
    return out


_NO_PROBE = StageProbe()


def fragment_stage_fixed(stream: FragmentStream, stats: dict | None = None, probe: StageProbe | None = None):
    """Colours (N, 3) uint16 of every fragment of ``stream``, exactly as the RTL computes them.

    Every light slot is evaluated on every fragment and the disabled ones are
    masked: the plain reading of the equation. ``stats`` and ``probe``: see
    :func:`run_fixed_stage`.
    """
    return run_fixed_stage(stream, _specification_slot, stats, probe)


def _specification_slot(inputs: StageInputs, i, acc_d, acc_s, stats, probe):
    cfg, tri, t = inputs.cfg, inputs.tri, inputs.t
    on = inputs.enabled[:, i]
    if cfg.diffuse_unit:
        off = inputs.off["diffuse"]
        live = on if off is None else on & ~off   # a unit switched off counts no event
        dot = _dot3(inputs.normals, slot_vector(cfg, tri, "light", i, t, inputs.bary))
        fd = diffuse_intensity(cfg, dot, live, stats)
        _add_term(acc_d, "diffuse", dot, fd, on, off, tri["diffuse_color"][i].take(t, axis=1), probe)
    if cfg.specular_unit:
        off = inputs.off["specular"]
        live = on if off is None else on & ~off
        dot = _dot3(inputs.normals, slot_vector(cfg, tri, "half", i, t, inputs.bary))
        addr = power_address(cfg, dot, live, stats)
        probe.see("power address", addr, on)
        fs = specular_intensity(cfg, inputs.tables, inputs.table_of, addr)
        _add_term(acc_s, "specular", dot, fs, on, off, tri["specular_color"][i].take(t, axis=1), probe)


def _add_term(acc, unit, dot, intensity, on, off, colour, probe):
    """``acc += I·colour`` on the enabled fragments, 0 where ``off`` switches the unit off,
    each signal shown to the probe."""
    term = ((intensity if off is None else switch_off(intensity, off)) * on) * colour
    for name, values in ((f"P ({unit})", dot), (f"f{unit[0]}", intensity), (f"term ({unit})", term)):
        probe.see(name, values, on)
    acc += term


# --- float64 -----------------------------------------------------------------------------------

def fragment_stage_float(stream: FloatFragmentStream):
    """Colours (N, 3) float64 in [0, 1]: the same algorithm without quantization.

    Powers are exact (``x**s``, with ``0**0 = 1``), nothing is rounded, and
    values saturate at 1.0 exactly where the fixed stage saturates.
    """
    cfg = stream.cfg
    frags, tri = stream.fragments, stream.triangles
    t = frags["triangle"].astype(np.intp)
    normals = frags["normal"]
    skip = np.zeros(len(frags), bool)
    if cfg.skip_unperturbed:
        skip = (normals[:, 0] == 0) & (normals[:, 1] == 0) & (normals[:, 2] == 1)
    lit = {unit: ~switched_off(cfg, frags, unit) for unit in UNITS}
    enabled = light_enables(cfg, tri["enable"][t], skip)
    shininess = tri["shininess"][t]
    acc_d = np.zeros((len(frags), 3))
    acc_s = np.zeros((len(frags), 3))

    def vector(name, i):
        if name + "_vertex" in tri.dtype.names:
            return np.einsum("nj,njc->nc", frags["bary"], tri[name + "_vertex"][t, i])
        return tri[name][t, i]

    for i in range(cfg.n_lights):
        on = enabled[:, i]
        if cfg.diffuse_unit:
            fd = np.clip(np.einsum("ij,ij->i", normals, vector("light", i)), 0.0, 1.0)
            acc_d += (fd * (on & lit["diffuse"]))[:, None] * tri["diffuse_color"][t, i]
        if cfg.specular_unit:
            x = np.clip(np.einsum("ij,ij->i", normals, vector("half", i)), 0.0, 1.0)
            fs = np.power(x, shininess)
            acc_s += (fs * (on & lit["specular"]))[:, None] * tri["specular_color"][t, i]
    return combine_float(cfg, frags["gouraud"], frags["texel"], acc_d, acc_s)


def combine_float(cfg: EngineConfig, gouraud, texel, acc_d, acc_s):
    if cfg.pipeline_order == "diffuse-texture-specular":
        return np.minimum(np.minimum(gouraud + acc_d, 1.0) * texel + acc_s, 1.0)
    return np.minimum(gouraud + acc_d + acc_s, 1.0) * texel
