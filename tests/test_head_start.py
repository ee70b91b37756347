"""The head start of a repeated co-simulation: the RTL's run begun from the cached words of the
last run of the same command, taken over only when every word is the engine's own.

Whatever the cache holds, the result is the run the engine would have made itself: the
same colours, cycles and counters; only ``head_start`` says which run it was.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from cosim_testing import verilator
from gbump.model.scene.builtin import BUILTIN_SCENES
from gbump.model.scene.description import load_scene
from gbump.testbench.simulation.model_stream import model_render
from gbump.testbench.simulation.stalls import StallPattern
from gbump.testbench.simulation.verilator import head_start

WORDS = ["cosim", "torus-spheres", "--size", "64x48"]
STALLS = StallPattern(3, 0.2, 0.3)


@pytest.fixture
def fresh(tmp_path, monkeypatch):
    """The default engine (built in the real cache), then a cache and a folder of the test's own;
    the head start's state is put back afterwards."""
    engine = verilator("default")
    stream = model_render(load_scene("torus-spheres"), engine.cfg, (64, 48), True)[0].stream
    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(head_start, "_words", None)
    monkeypatch.setattr(head_start, "_started", None)
    return engine, stream


def _same(a, b):
    assert np.array_equal(a.colors, b.colors) and a.cycles == b.cycles and a.counters == b.counters


def _first_run(engine, stream):
    head_start.start(WORDS)
    first = engine.run(stream, stalls=STALLS)
    assert first.head_start == "none"
    path = head_start._RUNS.path(head_start._key(WORDS))
    assert path.is_file()
    return first, path


def test_the_second_run_of_a_command_is_taken_and_the_same(fresh):
    engine, stream = fresh
    first, _ = _first_run(engine, stream)
    head_start.start(WORDS)
    assert head_start._started is not None   # running before the engine is asked
    second = engine.run(stream, stalls=STALLS)
    assert second.head_start == "taken"
    _same(first, second)


def _place(path, name):
    data = path.read_bytes()
    header = json.loads(data[16:16 + int.from_bytes(data[8:16], "little")])
    return header["arrays"][name]


@pytest.mark.parametrize("name, why", [("frag_words", "other fragment words"), ("state_words", "other state words"),
                                       ("first", "other first fragments"), ("load_at", "other table loads")])
def test_a_cached_word_that_differs_refuses_the_head_start(fresh, name, why):
    engine, stream = fresh
    first, path = _first_run(engine, stream)
    offset, nbytes = _place(path, name)
    assert nbytes > 0
    data = bytearray(path.read_bytes())
    data[offset + nbytes - 1] ^= 1    # the last word: the fragments' is compared only once packed
    path.write_bytes(bytes(data))
    head_start.start(WORDS)
    again = engine.run(stream, stalls=STALLS)
    assert again.head_start == f"refused ({why})"
    _same(first, again)


def test_other_stalls_refuse_the_head_start(fresh):
    engine, stream = fresh
    first, _ = _first_run(engine, stream)
    head_start.start(WORDS)
    other = engine.run(stream, stalls=StallPattern(4, 0.2, 0.3))
    assert other.head_start == "refused (another stream length or stall pattern)"
    assert other.cycles != first.cycles
    _same(other, engine.run(stream, stalls=StallPattern(4, 0.2, 0.3)))


def _rewrite_header(data, change):
    header_end = 16 + int.from_bytes(data[8:16], "little")
    header = json.loads(data[16:header_end])
    change(header)
    data[16:header_end] = json.dumps(header).encode().ljust(header_end - 16)


def _more_fragments(header):
    header["scalars"]["n_frags"] += 1


def _newer_library(header):   # the library's file has changed since (a rebuild in place)
    header["library_stat"][1] += 1


@pytest.mark.parametrize("damage", ["magic", "header", "truncated", "library", "sizes", "table"])
def test_a_damaged_file_starts_nothing(fresh, damage):
    engine, stream = fresh
    first, path = _first_run(engine, stream)
    data = bytearray(path.read_bytes())
    if damage == "magic":
        data[0] ^= 1
    elif damage == "header":
        data[20] = ord("}")
    elif damage == "truncated":
        del data[len(data) // 2:]
    elif damage == "library":
        _rewrite_header(data, _newer_library)
    elif damage == "sizes":   # the harness would read a fragment past the mapped words
        _rewrite_header(data, _more_fragments)
    else:   # a load of a power table past the mapped tables
        offset, nbytes = _place(path, "load_power")
        data[offset:offset + 8] = (1 << 20).to_bytes(8, "little")
    path.write_bytes(bytes(data))
    head_start.start(WORDS)
    assert head_start._started is None
    again = engine.run(stream, stalls=STALLS)
    assert again.head_start == "none"
    _same(first, again)


def test_a_run_larger_than_the_cache_is_not_kept(fresh, monkeypatch):
    engine, stream = fresh
    monkeypatch.setattr(head_start._RUNS, "limit", 1 << 12)
    monkeypatch.setattr(head_start._RUNS, "write", lambda key, fill: pytest.fail(f"{key} written"))
    head_start.start(WORDS)
    assert engine.run(stream, stalls=STALLS).head_start == "none"
    assert not head_start._RUNS.path(head_start._key(WORDS)).exists()


def test_a_head_start_nobody_claims_is_stopped(fresh):
    engine, stream = fresh
    _first_run(engine, stream)
    head_start.start(WORDS)
    run = head_start._started.run
    head_start.discard()
    assert not run.thread.is_alive() and head_start._started is None
    assert head_start.claim(engine.build.library, {}, {}) == (None, "none")


def _command(words, cwd):
    return subprocess.run([sys.executable, "-m", "gbump", *words], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_the_command_takes_its_head_start(tmp_path):
    """Through the ``gbump`` command itself: its second run reports the head start taken, and a
    command that fails with its run started ends with its one-line error all the same."""
    verilator("default")   # the build, in the cache the command finds
    scene = tmp_path / "scene.toml"
    scene.write_text(BUILTIN_SCENES["torus-spheres"])
    words = ["cosim", "scene.toml", "--size", "64x48", "--json"]
    docs = []
    try:
        for _ in range(2):
            done = _command(words, tmp_path)
            assert done.returncode == 0, done.stderr
            docs.append(json.loads(done.stdout))
        scene.unlink()
        failed = _command(words, tmp_path)
    finally:
        cwd = os.getcwd()
        os.chdir(tmp_path)
        head_start._RUNS.path(head_start._key(words)).unlink(missing_ok=True)   # the test's entry, not the user's
        os.chdir(cwd)
    assert [d["head_start"] for d in docs] == ["none", "taken"]
    assert docs[0]["cycles"] == docs[1]["cycles"] and docs[0]["counters"] == docs[1]["counters"]
    assert docs[1]["equal"]
    assert failed.returncode == 2 and failed.stderr.count("\n") == 1 and "scene.toml" in failed.stderr
