"""The on-disk cache: entries by content digest, bounded, and the assets it keeps equal to fresh ones."""

import numpy as np

import gbump.model.pipeline.prepare as prepare
from gbump.model.cache import DiskCache, digest
from gbump.model.config import EngineConfig
from gbump.model.scene.description import load_scene


def test_entries_round_trip_and_the_oldest_go(tmp_path, monkeypatch):
    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    store = DiskCache("test", limit_bytes=3000)
    a = np.arange(100, dtype=np.int64)
    store.store("a", {"x": a})
    assert np.array_equal(store.load("a")["x"], a) and store.load("a")["x"].dtype == a.dtype
    for key in "bcd":
        store.store(key, {"x": a})   # each about 1 kB: the cache keeps the most recent ones
    assert store.load("a") is None and store.load("d") is not None
    (tmp_path / "test" / "d.arrays").write_bytes(b"not an entry")
    assert store.load("d") is None   # a damaged entry is only missing
    assert digest(a) != digest(a.astype(np.int32)) and digest(a, "k") == digest(a.copy(), "k")


def test_second_preparation_takes_the_assets_from_disk(tmp_path, monkeypatch):
    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    monkeypatch.setattr(prepare, "_PALETTES", {})
    scene, cfg = load_scene("torus-spheres"), EngineConfig()
    fresh = prepare.prepare_scene(scene, cfg)
    monkeypatch.setattr(prepare, "_PALETTES", {})

    def refuse(*args, **kwargs):
        raise AssertionError("built again")

    monkeypatch.setattr(prepare, "build_palette", refuse)
    monkeypatch.setattr(prepare, "make_bump_map", refuse)
    monkeypatch.setattr(prepare, "bump_frames", refuse)
    monkeypatch.setattr(prepare, "vertex_tangents", refuse)
    monkeypatch.setattr(prepare, "object_mesh", refuse)
    again = prepare.prepare_scene(scene, cfg)
    geometry = [getattr(p.geometry, name) for p in (fresh, again) for name in prepare._GEOMETRY_NAMES]
    half = len(geometry) // 2
    for a, b in zip(geometry[:half] + list(fresh.frames + fresh.tangents),
                    geometry[half:] + list(again.frames + again.tangents), strict=True):
        assert _same(a, b)
    for a, b in zip(fresh.bump_maps, again.bump_maps, strict=True):
        assert _same(a.values, b.values)
    assert again.palette_of == fresh.palette_of
    for a, b in zip(fresh.palettes, again.palettes, strict=True):
        for name in ("normals", "codes", "indices"):
            assert _same(getattr(a, name), getattr(b, name))
        assert (a.mean_error_deg, a.max_error_deg) == (b.mean_error_deg, b.max_error_deg)


def _same(a, b) -> bool:
    """Equal bit for bit (-0.0 is not 0.0), in dtype and shape."""
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_a_kept_geometry_is_that_of_the_objects_transform_and_mesh_file(tmp_path, monkeypatch):
    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path / "cache"))
    obj = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\n"
    (tmp_path / "m.obj").write_text(obj)
    scene_file = tmp_path / "s.toml"
    text = ('[camera]\nposition = [0, 0, 4]\nup = [0, 1, 0]\n[[light]]\ntype = "distant"\ndirection = [0, 0, 1]\n'
            '[[object]]\nmesh = "obj"\nfile = "m.obj"\n')
    cfg = EngineConfig(normal_source="direct")

    def positions(scene_text):
        scene_file.write_text(scene_text)
        return prepare.prepare_scene(load_scene(scene_file), cfg).geometry.positions

    first = positions(text)
    assert _same(positions(text), first)                              # kept
    (tmp_path / "m.obj").write_text(obj.replace("v 1 1 0", "v 1 2 0"))
    assert positions(text)[2].tolist() == [1.0, 2.0, 0.0]             # another file: made anew
    (tmp_path / "m.obj").write_text(obj)
    assert positions(text + "scale = 2\n")[0].tolist() == [-2.0, -2.0, 0.0]   # another transform
    assert _same(positions(text), first)


def test_second_bound_comes_from_disk_equal_to_the_derivation(tmp_path, monkeypatch):
    import gbump.model.spec.bound_cache as bound_cache
    from gbump.model.spec.bounds import fragment_error_bound

    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    cfg = EngineConfig()
    fresh = bound_cache.stage_bounds(cfg, 8.0, 2)
    assert fresh == fragment_error_bound(cfg, 8.0, 2)
    bound_cache._cached.cache_clear()

    def refuse(*args, **kwargs):
        raise AssertionError("derived again")

    monkeypatch.setattr(bound_cache, "fragment_error_bound", refuse)
    again = bound_cache.stage_bounds(cfg, 8.0, 2)
    assert again == fresh and isinstance(again.lights, int)
    assert list((tmp_path / "bounds").glob("*.arrays"))
    bound_cache._cached.cache_clear()


def _arrays():
    return {
        "ints": np.arange(12, dtype=np.uint16).reshape(3, 4),
        "fortran": np.asfortranarray(np.arange(6.0).reshape(2, 3)),
        "strided": np.arange(20, dtype=np.int32)[::3],
        "scalar": np.array(2.5, dtype=np.float32),
        "empty": np.zeros((0, 3)),
        "flags": np.array([True, False]),
        "names": np.array(["a", "bcd"]),
        "records": np.zeros(2, dtype=[("x", "<i2"), ("y", "<f8", (3,))]),
        "last": np.array([-1, 7], dtype=np.int64),
    }


def test_every_kind_of_array_round_trips_whole_or_by_name(tmp_path, monkeypatch):
    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    store = DiskCache("test", limit_bytes=1 << 20)
    arrays = _arrays()
    store.store("k", arrays)
    for names in (None, ["last"], ["ints", "scalar"], ["records", "flags"], []):
        loaded = store.load("k", names)
        assert set(loaded) == set(arrays if names is None else names)
        for name, array in loaded.items():
            expected = arrays[name]
            assert array.dtype == expected.dtype and array.shape == expected.shape
            assert np.array_equal(array, expected)
    assert store.load("k", ["absent"]) is None


def test_a_cut_or_lengthened_entry_is_only_missing(tmp_path, monkeypatch):
    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    store = DiskCache("test", limit_bytes=1 << 20)
    store.store("k", _arrays())
    path = store.path("k")
    whole = path.read_bytes()
    for end in range(0, len(whole), 7):
        path.write_bytes(whole[:end])
        assert store.load("k") is None
    path.write_bytes(whole + b"\0")
    assert store.load("k") is None
    path.write_bytes(whole)
    assert store.load("k") is not None


def test_pruning_counts_old_entries_and_leaves_writers_temporaries(tmp_path, monkeypatch):
    import os

    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    store = DiskCache("test", limit_bytes=3000)
    folder = tmp_path / "test"
    folder.mkdir()
    old = folder / "old.npz"
    old.write_bytes(b"x" * 2000)
    os.utime(old, (1, 1))   # the least recently used
    writing = folder / ".k.arrays.tmp1.arrays"
    writing.write_bytes(b"x" * 2000)
    store.store("k", {"x": np.arange(100, dtype=np.int64)})
    assert not old.exists() and writing.exists() and store.load("k") is not None
