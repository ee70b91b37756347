"""Palettised bump normals: up to 256 orientations addressed by an 8-bit index.

``build_palette`` clusters a normal map into ``2**palette_index_bits``
orientations (spherical k-means on the distinct normals, weighted by how often
each occurs), quantizes them to the configuration's normal format and encodes
the map as indices. The palette is what a driver loads into the RTL's palette
memory; the angular error it adds is reported, not hidden.
"""

from __future__ import annotations

import numpy as np

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.interrupt import at_once
from gbump.model.progress import shown
from gbump.model.spec.compiled_groups import group_round_compiled
from gbump.model.spec.compiled_keys import unit_keys_compiled
from gbump.model.spec.compiled_nearest import nearest_compiled
from gbump.model.spec.fixedpoint import signed_code
from gbump.model.values import value

__all__ = ["Palette", "build_palette", "encode_normals"]

_UNPERTURBED = np.array([0.0, 0.0, 1.0])
_LARGEST = 1e150


@value(frozen=False)
class Palette:
    """A bump palette and the index map of the normal map it was built from.

    Attributes
    ----------
    normals : float64 (P, 3)
        The palette's unit orientations (what the ``float`` rendering uses).
    codes : int64 (P, 3)
        Their signed ``normal_bits`` codes (what the RTL's palette memory holds).
    indices : uint8/uint16 array of the map's shape without its last axis
    mean_error_deg, max_error_deg : float
        Angle between each map normal and its palette orientation.
    """

    normals: np.ndarray
    codes: np.ndarray
    indices: np.ndarray
    mean_error_deg: float
    max_error_deg: float


def encode_normals(palette_normals, normals, chunk: int = 1 << 14):
    """Index of the nearest palette orientation (largest dot product) of each normal."""
    flat = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    centres = np.asarray(palette_normals, dtype=np.float64).T
    out = np.empty(len(flat), dtype=np.int64)
    for start in range(0, len(flat), chunk):
        out[start:start + chunk] = np.argmax(flat[start:start + chunk] @ centres, axis=1)
    return out.reshape(np.shape(normals)[:-1])


@at_once
@shown("palette build")
def build_palette(cfg: EngineConfig, normal_map, iterations: int = 24, seed: int = 1) -> Palette:
    """Cluster ``normal_map`` (…, 3, unit vectors) into ``cfg.palette_entries`` orientations."""
    raw = np.asarray(normal_map, dtype=np.float64).reshape(-1, 3)
    # Two passes and no temporary: NaN fails either comparison, and x² of a component beyond
    # 1e150 would overflow the norm.
    if len(raw) == 0 or not (-_LARGEST < raw.min() and raw.max() < _LARGEST):
        raise GbumpError("normal map for the palette is empty or holds NaN, infinite or beyond ±1e150 "
                         "values")
    points, texel, weights, distinct = _distinct(raw)
    size = cfg.palette_entries
    keep_flat = _holds_flat(points)
    if len(distinct) <= size:
        centres = distinct[:]
    else:
        centres = _spherical_kmeans(distinct, weights.astype(np.float64), size, keep_flat, iterations, seed)
    if keep_flat:
        # The unperturbed normal must be exact: the skip of section 5.4.2 recognises its code.
        others = centres[centres @ _UNPERTURBED < 1 - 1e-12]
        centres = np.vstack([_UNPERTURBED, others])[:size]
    padded = np.vstack([centres, np.repeat(centres[:1], size - len(centres), axis=0)])
    index, angles = _encode(padded, points)
    np.degrees(np.arccos(np.clip(angles, -1.0, 1.0, out=angles), out=angles), out=angles)
    if texel is not None:
        index, angles = index.take(texel), angles.take(texel)
    dtype = np.uint8 if size <= 256 else np.uint16
    return Palette(
        normals=padded,
        codes=signed_code(padded, cfg.normal_bits),
        indices=index.astype(dtype).reshape(np.shape(normal_map)[:-1]),
        mean_error_deg=float(angles.mean()),
        max_error_deg=float(angles.max()),
    )


def _distinct(raw):
    """The distinct normals of the (n, 3) ``raw`` normals, as the palette weighs them: each normal
    made unit and rounded to 1e-9, equal rounded rows counted once (−0 and 0 alike).

    Returns ``(points, texel, weights, distinct)``: the unit normals of the map's distinct rows
    and each row's point (``texel``, None where each row is its own point); then, in order of the
    rounded x, then y, then z (``np.unique``'s order), how many rows each rounded row stands for
    (``weights``) and the rounded rows made unit again (``distinct``, rows made when asked for:
    :class:`_Rounded`).
    """
    bits = np.ascontiguousarray(raw).view(np.uint64)
    if _repeats(bits):
        # Every per-normal step runs once per distinct row (bit for bit; a 4096² map of sphere
        # caps has 20 times fewer), and ``texel`` spreads the results back to the rows exactly.
        unique, texel, counts = _groups(bits)
        rows = np.take(raw, unique, axis=0)
    else:
        rows, texel, counts = raw, None, None
    number = _number_bits(len(rows))
    with np.errstate(invalid="ignore", divide="ignore"):   # a row of zeros: told just below
        points, packed = unit_keys_compiled(rows, number) or _unit_keys(rows, number)
    if packed is None:   # a unit row's steps lie in ±1e9; NaN's do not
        raise GbumpError("normal map for the palette holds a normal of zero length (or too short to "
                         "make unit)")
    order, starts = _sorted_groups(packed, lambda which: _steps(np.take(points, which, axis=0)))
    del packed
    if counts is None:
        weights = np.diff(starts, append=len(order))
    else:
        weights = np.add.reduceat(counts.take(order), starts)
    return points, texel, weights, _Rounded(points, order.take(starts))


def _unit_keys(rows, bits: int):
    """``(points, packed)``: the (n, 3) ``rows`` made unit (:func:`_unit`) and the keys that sort
    their steps (:func:`_steps`, :func:`_packed` with row numbers of ``bits`` bits; None where a
    step lies beyond ±1e9). The specification of ``keys_kernel.c``."""
    points = _unit(rows)
    return points, _packed(_steps(points), bits)


def _steps(points):
    """Unit rows rounded in steps of 1e-9, as integers: ``np.round(points, 9)`` is
    rint(points·1e9)/1e9, so equal rounded rows are equal step rows (−0 and 0 alike, as
    np.unique compares them)."""
    scaled = points * 1e9
    return np.rint(scaled, out=scaled).astype(np.int64)


class _Rounded:
    """The rows ``_unit(np.round(points[members], 9))``, made when indexed: k-means weighs a
    sample of 16,384 distinct normals of a map's millions (:func:`_spherical_kmeans`).

    A member's own rounding, whose zeros keep their sign (np.unique keeps one member's row).
    """

    def __init__(self, points, members):
        self.points, self.members = points, members

    def __len__(self):
        return len(self.members)

    def __getitem__(self, which):
        return _unit(np.round(self.points[self.members[which]], 9))


def _holds_flat(points) -> bool:
    """Whether a distinct normal is the unperturbed one within 1e-12 (``distinct @ (0, 0, 1) >
    1 - 1e-12``). Every point of a group rounds to its group's row (zeros' signs aside), and
    rounding to 1e-9 and making unit again raise z by under 2e-9: only points with z > 1 − 1e-6
    can make such a row, and only those are rounded."""
    near = points[points[:, 2] > 1 - 1e-6]
    return bool(np.any(_unit(np.round(near, 9)) @ _UNPERTURBED > 1 - 1e-12))


# Grouping the raw rows first pays where rows repeat; where they hardly do (a smooth map's rows
# all differ), it is a pass as costly as the grouping of rounded rows it would shorten. A sample
# of every _SAMPLE_STEP-th row tells which: it repeats where the map does. (Many repeated rows
# left to the grouping of rounded rows would cost it more: they tie in its sort's key.)
_SAMPLE_STEP = 16
_DISTINCT_SHARE = 0.9


def _repeats(bits) -> bool:
    """Whether the rows of ``bits`` (n, 3) seem to repeat: fewer than 90 % of a sample distinct."""
    sample = np.ascontiguousarray(bits[::_SAMPLE_STEP])
    return len(_groups(sample)[0]) < _DISTINCT_SHARE * len(sample)


def _unit(rows):
    """``rows / np.linalg.norm(rows, axis=1, keepdims=True)`` in half the time, with the same
    arithmetic: the norm sums x², y² and z² in that order, here into one array in place."""
    rows = np.asarray(rows, dtype=np.float64)
    x, y, z = rows.T
    norm = x * x
    norm += y * y
    norm += z * z
    np.sqrt(norm, out=norm)
    return np.divide(rows, norm[:, None], out=np.empty_like(rows))


def _dot_rows(points, entries, index):
    """``np.einsum("ij,ij->i", points, entries[index])`` a column at a time, without the gathered
    rows: einsum sums the three products as (x + z) + y, and so does this (in two arrays, each
    written in place: a map's every temporary would be fresh memory to fault in)."""
    x, y, z = points.T
    dot = entries[:, 0].take(index)
    dot *= x
    term = entries[:, 2].take(index)
    term *= z
    dot += term
    np.take(entries[:, 1], index, out=term)
    term *= y
    dot += term
    return dot


# The nearest-entry search's dot products may round otherwise than the matrix product's of
# encode_normals (by 1e-16): a lead larger than this keeps its best entry under either rounding.
_SAFE_LEAD = 1e-8


def _encode(palette_normals, points):
    """``encode_normals(palette_normals, points)`` and each point's dot product with its entry
    (as :func:`_dot_rows` makes it): the nearest-entry search by cells, then every entry weighed
    for the points whose best entry leads the next by too little to trust."""
    best, lead, dot = _nearest_by_cells(np.asarray(palette_normals, dtype=np.float64), points)
    close = np.flatnonzero(lead <= _SAFE_LEAD)
    if len(close):
        near = np.take(points, close, axis=0)
        best[close] = encode_normals(palette_normals, near)
        dot[close] = _dot_rows(near, palette_normals, best[close])
    return best, dot


# The cells of the nearest-entry search: a grid of the (x, y) plane per sign of z, with about
# this many points a cell (fewer cells cost less to set up, smaller ones have fewer candidates).
# NumPy gathers each point's candidates, so small cells pay; the compiled search weighs a few
# candidates more for nothing but looks a point's cell up in tables that many cells put beyond
# the caches (a 4096² map's search: 0.9 s with 16 points a cell, 0.4 s with 256; a noise map's
# 2.5 and 0.6 s).
_CELL_POINTS = 16
_COMPILED_CELL_POINTS = 256
# Entries that trail a cell's best by more than this (beyond the cell's own spread) are left out
# of its candidates; any lead found within the candidates larger than _SAFE_LEAD is then a lead
# over every entry.
_CELL_MARGIN = 2 * _SAFE_LEAD
_CELL_CHUNK = 1 << 18


def _grid(n: int, per_cell: int) -> int:
    """Cells a side of each of the search's two grids for ``n`` points, about ``per_cell`` a cell."""
    return int(np.clip(np.sqrt(n / (2 * per_cell)), 1, 2048))


def _nearest_by_cells(centres, points):
    """Per unit ``point``: the entry of ``centres`` (P, 3) with the largest dot product, its
    lead over the next entry (inf where no other entry comes within ``_CELL_MARGIN``) and the
    dot product with it (as :func:`_dot_rows` makes it).

    Each point n lies in a cell of nearby points, one of which, m, stands for
    it, within the cell's spread r ≥ |n − m|. With b m's best entry, any entry
    c gives ``n·b − n·c = m·(b − c) + (n − m)·(b − c) ≥ m·(b − c) − r·|b − c|``:
    an entry with ``m·(b − c) > r·|b − c| + _CELL_MARGIN`` trails n's best by
    more than the margin at every point of the cell. The others are the
    cell's candidates, a few entries where a palette has hundreds, and only
    those are weighed per point.
    """
    gram = centres @ centres.T
    square = np.diag(gram)
    # |b − c| between every two entries (rounding is far inside the margin).
    apart = np.sqrt(np.maximum(square[:, None] + square[None, :] - 2 * gram, 0.0))
    compiled = nearest_compiled(centres, points, apart, _grid(len(points), _COMPILED_CELL_POINTS), _CELL_MARGIN)
    if compiled is not None:
        return compiled
    g = _grid(len(points), _CELL_POINTS)
    ix = np.clip(((points[:, 0] + 1.0) * (g / 2)).astype(np.intp), 0, g - 1)
    iy = np.clip(((points[:, 1] + 1.0) * (g / 2)).astype(np.intp), 0, g - 1)
    cell = (ix * g + iy) * 2 + (points[:, 2] < 0)
    member = np.zeros(2 * g * g, np.intp)
    member[cell] = np.arange(len(points))                 # some member of each cell stands for it
    occupied = np.flatnonzero(np.bincount(cell, minlength=2 * g * g))
    number = np.zeros(2 * g * g, np.intp)
    number[occupied] = np.arange(len(occupied))
    of = number.take(cell)
    stand = points[member[occupied]]
    spread = np.zeros(len(occupied))
    np.maximum.at(spread, of, np.linalg.norm(points - stand.take(of, axis=0), axis=1))
    candidate = np.empty((len(occupied), len(centres)), bool)
    step = max(_CELL_CHUNK // len(centres), 1)
    for a in range(0, len(occupied), step):
        dots = stand[a:a + step] @ centres.T
        top = np.argmax(dots, axis=1)
        behind = dots[np.arange(len(dots)), top][:, None] - dots
        candidate[a:a + len(dots)] = behind <= spread[a:a + step, None] * apart[top] + _CELL_MARGIN
    count = candidate.sum(axis=1)
    best = np.empty(len(points), np.intp)
    lead = np.full(len(points), np.inf)
    # The points in order of their cell's candidate count (a radix sort of small integers).
    by_count = np.argsort(count.astype(np.uint16).take(of), kind="stable")
    ends = np.cumsum(np.bincount(count, weights=np.bincount(of, minlength=len(occupied))).astype(np.intp))
    slot = np.zeros(len(occupied), np.intp)
    for k in np.flatnonzero(np.diff(np.concatenate([[0], ends]))):
        cells = np.flatnonzero(count == k)
        table = np.nonzero(candidate[cells])[1].reshape(len(cells), k)   # each cell's, in entry order
        slot[cells] = np.arange(len(cells))
        start = ends[k - 1] if k else 0
        for a in range(start, ends[k], _CELL_CHUNK):
            rows = by_count[a:min(a + _CELL_CHUNK, ends[k])]
            entries = table[slot.take(of.take(rows))]
            if k == 1:
                best[rows] = entries[:, 0]
                continue
            dots = np.einsum("nj,nkj->nk", points[rows], centres[entries])
            top = np.argmax(dots, axis=1)
            at = np.arange(len(rows))
            best[rows] = entries[at, top]
            value = dots[at, top]
            dots[at, top] = -np.inf
            lead[rows] = value - dots.max(axis=1)
    return best, lead, _dot_rows(points, centres, best)


# A unit normal's rounding to 1e-9 in steps: integers in [-_STEPS, _STEPS].
_STEPS = 10 ** 9


def _number_bits(n: int) -> int:
    """The bits of a row's number among ``n`` rows that :func:`_packed` keeps (at least 2)."""
    return max((n - 1).bit_length(), 2)


def _keys(steps):
    """Each row's x and y steps in one key below 2**62, in their order: (x + b)(2b + 1) + (y + b)."""
    b = _STEPS
    return (steps[:, 0] + b) * (2 * b + 1) + (steps[:, 1] + b)


def _packed(steps, bits: int):
    """Each row's key (:func:`_keys`) without its ``bits − 2`` low bits, then the row's number in
    ``bits`` bits, as one uint64 (62 − (bits − 2) + bits = 64); None where a step lies beyond ±1e9."""
    if len(steps) and (steps.max() > _STEPS or steps.min() < -_STEPS):
        return None
    packed = (_keys(steps) >> (bits - 2)).view(np.uint64) << np.uint64(bits)
    packed |= np.arange(len(steps), dtype=np.uint64)
    return packed


def _sorted_groups(packed, steps_of):
    """Rows of integer steps in ``np.unique(steps, axis=0)``'s order, from their packed keys
    (:func:`_packed`, which become the order in place) and ``steps_of(rows)``, the steps of
    the rows numbered ``rows``: ``(order, starts)``, the row numbers ordered by x, then y,
    then z, then number (``np.lexsort((z, y, x))``), and where each group of equal rows
    starts in ``order``. So np.unique's first rows are ``order[starts]`` and its counts
    ``np.diff(starts, append=n)``.

    Sorting the packed keys, several times faster than an argsort, orders the
    rows by x and y, except among rows whose keys' high bits tie: only the
    steps of those are asked for, to order them again by the whole key and
    then by z, and only they are compared for equality.
    """
    n = len(packed)
    bits = _number_bits(n)
    packed.sort()
    high = packed >> np.uint64(bits)
    tie = np.flatnonzero(high[1:] == high[:-1])
    del high
    packed &= np.uint64((1 << bits) - 1)
    order = packed.view(np.intp)   # the row numbers, below 2**bits
    new = np.ones(n, bool)   # where a group starts: at every row whose high bits are its own
    if len(tie):
        # The tied rows lie in runs of equal high bits, the runs in their order; ordering them all by
        # the whole key (whose order is the high bits' order) and z keeps each in its run, and a
        # stable sort keeps equal rows in the order of their numbers. Equal rows tie, so only tied
        # rows can belong to a group of more than one.
        runs = np.union1d(tie, tie + 1)
        within = order[runs]
        tied = steps_of(within)
        key, z = _keys(tied), tied[:, 2]
        by = np.lexsort((z, key))
        order[runs] = within[by]
        key, z = key[by], z[by]
        new[runs[1:][(key[1:] == key[:-1]) & (z[1:] == z[:-1])]] = False
    return order, np.flatnonzero(new)


def _groups(rows, salt: int = 0):
    """(first row of each group of equal rows, each row's group, each group's size) of uint64 rows.

    A hash table in arrays instead of ``np.unique(axis=0)``'s sort of whole
    rows (52 s on a 4096² map): each round (:func:`_group_round`) groups the
    rows equal to their slot's representative; the rows that differ from theirs
    (hash collisions) are grouped again with another hash (``salt``), and by a
    sort after eight rounds. Which row represents a slot does not matter.
    """
    bits = np.ascontiguousarray(rows)
    slots = _slots(len(bits))
    first, group = group_round_compiled(bits, salt, slots) or _group_round(bits, salt, slots)
    odd = np.flatnonzero(group < 0)
    if len(odd):
        if salt < 8:
            head, where, _ = _groups(bits[odd], salt + 1)   # another hash: fewer collide each time
        else:
            _, head, where = np.unique(bits[odd], axis=0, return_index=True, return_inverse=True)
        group[odd] = len(first) + where.reshape(-1)
        first = np.concatenate([first, odd[head]])
    return first, group, np.bincount(group, minlength=len(first))


def _slots(n: int) -> int:
    """Twice as many slots as rows (at least): fewer rows collide, and fewer go round again."""
    return 2 << max(n - 1, 1).bit_length()


def _group_round(bits, salt: int, slots: int):
    """One round of :func:`_groups`: (the representatives of the ``slots`` slots that equal
    themselves, in row order; each row's group, the number of its slot's representative among
    them, or -1 for a row that differs from it). The specification of ``group_kernel.c``."""
    n = len(bits)
    key = (bits[:, 0] + np.uint64(salt)) * np.uint64(0x9E3779B97F4A7C15)
    key ^= (key >> np.uint64(29)) ^ (bits[:, 1] * np.uint64(0xBF58476D1CE4E5B9))
    key ^= (key >> np.uint64(31)) ^ (bits[:, 2] * np.uint64(0x94D049BB133111EB))
    key ^= key >> np.uint64(32)
    slot = (key & np.uint64(slots - 1)).astype(np.intp)
    owner = np.zeros(slots, np.intp)
    owner[slot] = np.arange(n)   # the last row written to a slot represents it
    rep = owner.take(slot)
    alike = bits[:, 0].take(rep) == bits[:, 0]
    for column in range(1, bits.shape[1]):
        alike &= bits[:, column].take(rep) == bits[:, column]
    first = np.flatnonzero(rep == np.arange(n))
    number = np.zeros(n, np.int64)
    number[first] = np.arange(len(first))
    return first, np.where(alike, number.take(rep), -1)


_CLUSTER_POINTS = 1 << 14  # k-means runs on at most this many distinct normals


def _spherical_kmeans(points, weights, k, keep_flat, iterations, seed):
    """``k`` centres of the distinct normals ``points`` (an array, or rows made when indexed:
    :class:`_Rounded`) weighted by ``weights``."""
    rng = np.random.default_rng(seed)
    if len(points) > _CLUSTER_POINTS:
        # A weighted sample is enough to place the centres; every normal of the
        # map is still encoded against them exactly (``encode_normals``).
        pick = rng.choice(len(points), _CLUSTER_POINTS, replace=False, p=weights / weights.sum())
        points, weights = points[pick], weights[pick]
    else:
        points = points[:]
    centres = _kmeans_pp(points, weights, k, keep_flat, rng)
    previous = None
    for _ in range(iterations):
        label = encode_normals(centres, points)
        if previous is not None and np.array_equal(label, previous):
            break
        previous = label
        sums = np.zeros_like(centres)
        np.add.at(sums, label, points * weights[:, None])
        norms = np.linalg.norm(sums, axis=1)
        empty = norms == 0
        sums[~empty] /= norms[~empty, None]
        sums[empty] = centres[empty]
        if keep_flat:
            sums[0] = _UNPERTURBED
        centres = sums
    return centres


def _kmeans_pp(points, weights, k, keep_flat, rng):
    """k-means++ seeding on the sphere (distance 1 - cos), weighted by occurrence."""
    first = _UNPERTURBED if keep_flat else points[rng.choice(len(points), p=weights / weights.sum())]
    centres = [first]
    gap = np.maximum(1.0 - points @ first, 0.0)
    for _ in range(1, k):
        p = gap * weights
        if p.sum() <= 0:
            break
        c = points[rng.choice(len(points), p=p / p.sum())]
        centres.append(c)
        gap = np.minimum(gap, np.maximum(1.0 - points @ c, 0.0))
    while len(centres) < k:
        centres.append(centres[0])
    return np.array(centres)
