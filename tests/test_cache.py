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
    (tmp_path / "test" / "d.npz").write_bytes(b"not a zip")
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
    again = prepare.prepare_scene(scene, cfg)
    for a, b in zip(fresh.frames + fresh.tangents, again.frames + again.tangents, strict=True):
        assert np.array_equal(a, b) and a.dtype == b.dtype and a.shape == b.shape
    for a, b in zip(fresh.bump_maps, again.bump_maps):
        assert np.array_equal(a.values, b.values) and a.values.dtype == b.values.dtype
    for a, b in zip(fresh.palettes, again.palettes):
        for name in ("normals", "codes", "indices"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
            assert getattr(a, name).dtype == getattr(b, name).dtype
        assert (a.mean_error_deg, a.max_error_deg) == (b.mean_error_deg, b.max_error_deg)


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
    assert list((tmp_path / "bounds").glob("*.npz"))
    bound_cache._cached.cache_clear()
