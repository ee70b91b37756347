import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.spec.fixedpoint import decode_signed
from gbump.model.spec.palette import build_palette, encode_normals
from gbump.model.spec.power_table import power_table
from gbump.testbench.simulation.stimulus import unit


def test_power_table_endpoints_and_shape():
    cfg = EngineConfig()
    t = power_table(cfg, 32.0)
    assert t.shape == (256,) and t[0] == 0 and t[-1] == cfg.power_one
    assert np.all(np.diff(t) >= 0)
    assert np.all(power_table(cfg, 0.0) == cfg.power_one)  # 0**0 = 1
    assert np.array_equal(power_table(cfg, 1.0), np.floor(np.arange(256) / 255 * cfg.power_one + 0.5))


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_power_table_rejects_bad_shininess(bad):
    with pytest.raises(GbumpError, match="shininess must be a finite number >= 0"):
        power_table(EngineConfig(), bad)


def test_palette_from_a_smooth_map_has_small_angular_error():
    cfg = EngineConfig()
    y, x = np.mgrid[0:64, 0:64] / 64
    normals = unit(np.stack([np.sin(6 * x) * 0.5, np.cos(5 * y) * 0.5, np.ones_like(x)], -1))
    pal = build_palette(cfg, normals)
    assert pal.codes.shape == (256, 3) and pal.indices.shape == (64, 64) and pal.indices.dtype == np.uint8
    assert pal.max_error_deg < 6.0 and pal.mean_error_deg < 2.0
    decoded = decode_signed(pal.codes, cfg.normal_bits)
    assert np.abs(decoded - pal.normals).max() <= 2.0 ** -(cfg.normal_bits - 1)
    # The reported error is the real one.
    cos = np.einsum("...j,...j->...", normals, pal.normals[pal.indices])
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() == pytest.approx(pal.max_error_deg)


def test_palette_keeps_the_unperturbed_normal_exact():
    cfg = EngineConfig()
    normals = unit(np.random.default_rng(0).normal(size=(5000, 3)) * [0.3, 0.3, 0] + [0, 0, 1])
    normals[::3] = (0, 0, 1)
    pal = build_palette(cfg, normals)
    assert tuple(pal.codes[0]) == (0, 0, cfg.normal_one - 1)
    assert np.all(pal.indices[::3] == 0)


def test_palette_of_a_constant_map_is_exact():
    cfg = EngineConfig(palette_index_bits=4)
    normals = np.tile(unit([0.2, -0.1, 1.0]), (32, 32, 1))
    pal = build_palette(cfg, normals)
    assert pal.max_error_deg < 1e-6 and np.all(pal.indices == pal.indices.flat[0])
    assert len(pal.codes) == 16


def test_palette_small_maps_are_exact_and_encoding_is_nearest():
    cfg = EngineConfig(palette_index_bits=3)
    normals = unit(np.random.default_rng(2).normal(size=(8, 3)))
    pal = build_palette(cfg, normals)
    assert pal.max_error_deg < 1e-6
    probe = unit(np.random.default_rng(3).normal(size=(100, 3)))
    idx = encode_normals(pal.normals, probe)
    best = np.max(probe @ pal.normals.T, axis=1)
    assert np.allclose(np.einsum("ij,ij->i", probe, pal.normals[idx]), best)


@pytest.mark.parametrize("bad, match", [(np.nan, "NaN"), (np.inf, "infinite"), (-1e200, "beyond"),
                                        (0.0, "zero length"), (1e-170, "zero length")])
def test_palette_rejects_normals_it_cannot_make_unit(bad, match):
    repeated = np.tile([0.2, -0.1, 1.0], (40, 30, 1))
    distinct = repeated + np.random.default_rng(1).normal(0, 1e-3, repeated.shape)   # hardly repeat
    for normals in (repeated, distinct):
        normals[7, 3] = [bad, bad, bad]
        with pytest.raises(GbumpError, match=match):
            build_palette(EngineConfig(), normals)


def test_grouping_equals_unique_through_hash_collisions():
    from gbump.model.spec.palette import _groups

    rng = np.random.default_rng(3)
    for n, values in ((16, 16), (500, 40), (3000, 2900)):   # the first fills every slot: collisions
        rows = rng.integers(0, values, (n, 1)) * np.array([[7, -3, 1]]) + rng.integers(0, 2, (n, 3))
        first, group, counts = _groups(rows.astype(np.int64).view(np.uint64))
        assert np.array_equal(rows[first][group], rows)
        assert len(first) == len(np.unique(rows, axis=0)) and counts.sum() == n
        assert np.array_equal(counts, np.bincount(group))


def test_palette_of_repeated_and_distinct_normals_as_by_whole_rows():
    # The palette made once per distinct normal is the one made from every texel.
    from gbump.model.spec.palette import _spherical_kmeans, _UNPERTURBED

    rng = np.random.default_rng(5)
    cfg = EngineConfig(palette_index_bits=5)
    tile = rng.normal(size=(12, 12, 3)) * [0.3, 0.3, 1]
    normals = np.tile(tile, (6, 6, 1))
    normals[:3] = rng.normal(size=(3, 72, 3)) * [0.3, 0.3, 1] + [0, 0, 2]
    pal = build_palette(cfg, normals)
    flat = normals.reshape(-1, 3) / np.linalg.norm(normals.reshape(-1, 3), axis=1, keepdims=True)
    distinct, weights = np.unique(np.round(flat, 9), axis=0, return_counts=True)
    distinct /= np.linalg.norm(distinct, axis=1, keepdims=True)
    centres = _spherical_kmeans(distinct, weights.astype(np.float64), 32, False, 24, 1)
    assert not np.any(distinct @ _UNPERTURBED > 1 - 1e-12)
    assert np.array_equal(pal.normals, centres)
    assert np.array_equal(pal.indices.reshape(-1), encode_normals(centres, flat))


@pytest.mark.parametrize("repeats", [True, False])
def test_the_palette_is_one_whether_or_not_the_raw_rows_are_grouped_first(repeats, monkeypatch):
    # Both ways through _distinct, on a map whose rows mostly differ but also repeat, and round alike
    # with zeros of both signs: the same palette, indices and errors, and the specification's.
    import gbump.model.spec.palette as palette

    rng = np.random.default_rng(9)
    normals = rng.normal(size=(96, 80, 3)) * [0.3, 0.3, 1]
    normals[::7] = [0.0, 0.0, 1.0]
    normals[:, ::5] = [-0.0, 0.0, 1.0]
    normals[1::9] = [1e-12, -1e-12, 1.0]
    normals[2::11, ::3] = [0.3, -0.2, 0.9]   # a repeated normal that k-means weighs
    cfg = EngineConfig(palette_index_bits=5)
    monkeypatch.setattr(palette, "_repeats", lambda bits: repeats)
    pal = build_palette(cfg, normals)
    flat = normals.reshape(-1, 3) / np.linalg.norm(normals.reshape(-1, 3), axis=1, keepdims=True)
    distinct, weights = np.unique(np.round(flat, 9), axis=0, return_counts=True)
    distinct /= np.linalg.norm(distinct, axis=1, keepdims=True)
    keep_flat = bool(np.any(distinct @ palette._UNPERTURBED > 1 - 1e-12))
    centres = palette._spherical_kmeans(distinct, weights.astype(np.float64), 32, keep_flat, 24, 1)
    others = centres[centres @ palette._UNPERTURBED < 1 - 1e-12]
    centres = np.vstack([palette._UNPERTURBED, others])[:32]
    assert keep_flat and np.array_equal(pal.normals, centres)
    assert np.array_equal(pal.indices.reshape(-1), encode_normals(centres, flat))


def _cell_test_points(seed):
    # Clustered and spread normals, both hemispheres, grazing ones, and points halfway between two
    # entries (exact ties), against palettes with repeated entries (as padding makes them).
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(40, 3)) * [1, 1, 3]
    centres = np.vstack([centres, centres[:3]])
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    points = np.vstack([rng.normal(size=(20000, 3)) * [0.2, 0.2, 1], rng.normal(size=(5000, 3)),
                        rng.normal(size=(2000, 3)) * [1, 1, 1e-3],
                        centres[rng.integers(0, 43, 3000)] + centres[rng.integers(0, 43, 3000)]])
    points = points[np.linalg.norm(points, axis=1) > 1e-6]
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    return centres, points


@pytest.mark.parametrize("path", ["compiled", "numpy"])
@pytest.mark.parametrize("seed", range(3))
def test_the_nearest_entry_by_cells_is_the_nearest_by_every_dot_product(seed, path, monkeypatch):
    import gbump.model.spec.palette as palette
    from gbump.model.spec.palette import _SAFE_LEAD, _dot_rows, _encode, _nearest_by_cells

    if path == "numpy":
        monkeypatch.setattr(palette, "nearest_compiled", lambda *args: None)
    centres, points = _cell_test_points(seed)
    best, lead, dot = _nearest_by_cells(centres, points)
    assert dot.tobytes() == _dot_rows(points, centres, best).tobytes()
    dots = points @ centres.T
    order = np.sort(dots, axis=1)
    true_lead = order[:, -1] - order[:, -2]
    safe = lead > _SAFE_LEAD
    assert np.array_equal(best[safe], np.argmax(dots, axis=1)[safe])
    # A lead is never overstated beyond rounding, and only near-ties are left to the full search.
    assert np.all(true_lead[safe] > _SAFE_LEAD - 1e-12)
    assert np.all(lead[~safe] <= _SAFE_LEAD) and np.all(true_lead[~safe] <= 2 * _SAFE_LEAD + 1e-12)
    assert 0 < np.count_nonzero(~safe) < len(points) // 5
    # The points halfway between entries, whose best by cells is not the matrix product's, are
    # encoded with every entry, and their dot products made again.
    specified = encode_normals(centres, points)
    assert np.count_nonzero(best != specified) > 10
    index, dot = _encode(centres, points)
    assert np.array_equal(index, specified) and dot.tobytes() == _dot_rows(points, centres, specified).tobytes()


@pytest.mark.parametrize("seed", range(3))
def test_the_compiled_nearest_search_is_the_numpy_search(seed, monkeypatch):
    # The compiled search's cells are larger than NumPy's: the same best entries wherever either
    # trusts its lead all the same, and the same points left to the full search. Where an entry trails by less than the margin it is a candidate of both, and the leads
    # differ by rounding only; a farther one may be a candidate of one only (either is exact).
    import gbump.model.spec.palette as palette
    from gbump.model.spec.palette import _SAFE_LEAD, _nearest_by_cells

    centres, points = _cell_test_points(seed)
    compiled = _nearest_by_cells(centres, points)
    if palette.nearest_compiled(centres, points[:1], np.zeros((len(centres),) * 2), 1, 0.0) is None:
        pytest.skip("no C compiler")
    monkeypatch.setattr(palette, "nearest_compiled", lambda *args: None)
    specified = _nearest_by_cells(centres, points)
    trusted = (compiled[1] > _SAFE_LEAD) | (specified[1] > _SAFE_LEAD)
    assert np.array_equal(compiled[1] > _SAFE_LEAD, specified[1] > _SAFE_LEAD)
    assert np.array_equal(compiled[0][trusted], specified[0][trusted])
    assert compiled[2][trusted].tobytes() == specified[2][trusted].tobytes()   # the same dot products
    near = specified[1] <= palette._CELL_MARGIN
    assert np.array_equal(compiled[1] <= palette._CELL_MARGIN, near) and np.count_nonzero(near) > 100
    assert np.allclose(compiled[1][near], specified[1][near], rtol=0, atol=1e-14)


def test_the_column_steps_are_numpys_row_steps():
    # _unit and _dot_rows equal, bit for bit, the NumPy expressions they stand for.
    from gbump.model.spec.palette import _dot_rows, _unit

    rng = np.random.default_rng(5)
    rows = rng.normal(size=(100_001, 3)) * np.exp(rng.uniform(-30, 30, (100_001, 1)))
    assert _unit(rows).tobytes() == (rows / np.linalg.norm(rows, axis=1, keepdims=True)).tobytes()
    entries, index = rng.normal(size=(256, 3)), rng.integers(0, 256, len(rows))
    assert _dot_rows(rows, entries, index).tobytes() == np.einsum("ij,ij->i", rows, entries[index]).tobytes()


def test_the_sorted_groups_are_numpys_unique_rows():
    from gbump.model.spec.palette import _number_bits, _packed, _sorted_groups

    rng = np.random.default_rng(3)
    b = 10 ** 9
    rows = np.vstack([rng.integers(-b, b + 1, (5000, 3)), rng.integers(-2, 3, (200, 3)),
                      [[b, b, b], [-b, -b, -b], [b, -b, 0], [b, -b, 1]],
                      # one x and nearby y: keys whose high bits tie
                      np.c_[np.full(300, 7), rng.integers(0, 1 << 14, 300), rng.integers(-3, 4, 300)]])
    rows = np.vstack([rows, rows[rng.integers(0, len(rows), 2000)]])   # and repeated rows
    rows = rows[rng.permutation(len(rows))]
    for case in (rows, rows[:1], rows[:2]):
        _, first, counts = np.unique(case, axis=0, return_index=True, return_counts=True)
        order, starts = _sorted_groups(_packed(case, _number_bits(len(case))), lambda which: case[which])
        assert np.array_equal(order, np.lexsort(case.T[::-1]))   # by x, y, z, then row number
        assert np.array_equal(order[starts], first)
        assert np.array_equal(np.diff(starts, append=len(case)), counts)
    assert _packed(rows * 3, _number_bits(len(rows))) is None   # beyond ±1e9: no key


@pytest.mark.parametrize("n", [1, 2, 3, 1000, 70_001])
def test_the_compiled_unit_keys_are_the_numpy_keys(n):
    # Rows of every scale, with zeros of both signs, exact halves of a step (rint's ties to even)
    # and rows along an axis; a row of zeros leaves the grouping to NumPy.
    from gbump.model.spec.compiled_keys import unit_keys_compiled
    from gbump.model.spec.palette import _number_bits, _unit_keys

    rng = np.random.default_rng(n)
    rows = rng.normal(size=(n, 3)) * np.exp(rng.uniform(-30, 30, (n, 1)))
    rows[::5, :2] = [-0.0, 0.0]
    rows[1::7] = [[0.5e-9, -2.5e-9, 1.0]]
    rows[2::11] = [[0.0, -3.0, 0.0]]
    bits = _number_bits(n)
    compiled = unit_keys_compiled(rows, bits)
    if compiled is None:
        pytest.skip("no C compiler")
    for ours, specified in zip(compiled, _unit_keys(rows, bits)):
        assert ours.dtype == specified.dtype and ours.tobytes() == specified.tobytes()
    rows[n // 2] = 0.0
    with np.errstate(invalid="ignore"):   # 0 / 0
        assert unit_keys_compiled(rows, bits) is None and _unit_keys(rows, bits)[1] is None


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**16), n=st.integers(0, 3000), values=st.integers(1, 4000),
       slot_bits=st.integers(0, 13), salt=st.integers(0, 8))
def test_the_compiled_grouping_round_is_the_numpy_round(seed, n, values, slot_bits, salt):
    # Few slots make most rows collide with their slot's representative; many make few.
    from gbump.model.spec.compiled_groups import group_round_compiled
    from gbump.model.spec.palette import _group_round

    rng = np.random.default_rng(seed)
    rows = rng.integers(0, values, (n, 1)) * np.array([[7, -3, 1]]) + rng.integers(0, 2, (n, 3))
    bits = rows.astype(np.int64).view(np.uint64)
    compiled = group_round_compiled(bits, salt, 1 << slot_bits)
    if compiled is None:
        pytest.skip("no C compiler")
    first, group = _group_round(bits, salt, 1 << slot_bits)
    assert np.array_equal(compiled[0], first) and np.array_equal(compiled[1], group)


@pytest.mark.parametrize("pattern", ["sphere-caps", "mexican-hat", "bricks"])
def test_the_palette_with_the_compiled_kernels_is_the_numpy_palette(pattern, monkeypatch):
    from gbump.model.scene.heightfield import height_field, normals_from_heights
    import gbump.model.spec.palette as palette

    normals = normals_from_heights(height_field(pattern, 192, 160, {}, "bump"))
    compiled = build_palette(EngineConfig(), normals)
    monkeypatch.setattr(palette, "group_round_compiled", lambda *args: None)
    monkeypatch.setattr(palette, "nearest_compiled", lambda *args: None)
    monkeypatch.setattr(palette, "unit_keys_compiled", lambda *args: None)
    specified = build_palette(EngineConfig(), normals)
    assert compiled.normals.tobytes() == specified.normals.tobytes()
    assert np.array_equal(compiled.codes, specified.codes) and np.array_equal(compiled.indices, specified.indices)
    assert (compiled.mean_error_deg, compiled.max_error_deg) == (specified.mean_error_deg, specified.max_error_deg)
