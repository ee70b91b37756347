"""``model/toml_cache.py`` against ``tomllib``, its specification: every parse it gives is the parser's."""

import math
import tomllib
from pathlib import Path

import pytest

import gbump.model
from gbump.model.errors import SceneError
from gbump.model.toml_cache import parse_toml

ROOT = Path(gbump.model.__file__).parent.parent
FILES = sorted({*ROOT.glob("model/**/*.toml"), *ROOT.glob("docs/examples/*.toml")})
EDGES = [
    "a = nan\nb = -0.0\nc = inf\nd = -inf\n",
    "big = 123456789012345678901234567890\nneg = -9223372036854775809\n",
    'unicode = "é ✓ \\u0000"\nempty = ""\n[t]\nlist = [[1, 2], [], [true, false, 1.5]]\n',
    "[[o]]\nx = 1\n[[o]]\ny = { z = [1, 2.0] }\n",
    "",
]


def _typed(value):
    """The value with every type in it, and NaN as a name: equal exactly when the parses are."""
    if isinstance(value, dict):
        return ("dict", [(key, _typed(item)) for key, item in value.items()])
    if isinstance(value, list):
        return ("list", [_typed(item) for item in value])
    if isinstance(value, float) and math.isnan(value):
        return ("float", "nan")
    if isinstance(value, float):
        return ("float", value, math.copysign(1.0, value))
    return (type(value).__name__, value)


@pytest.fixture
def cache_root(tmp_path, monkeypatch):
    monkeypatch.setenv("GBUMP_CACHE", str(tmp_path))
    return tmp_path


@pytest.mark.parametrize("text", [path.read_text() for path in FILES] + EDGES,
                         ids=[path.name for path in FILES] + [f"edge{i}" for i in range(len(EDGES))])
def test_a_kept_parse_is_the_parsers(cache_root, monkeypatch, text):
    expected = _typed(tomllib.loads(text))
    assert _typed(parse_toml(text, "f.toml", SceneError)) == expected   # parsed, and kept
    monkeypatch.setattr(tomllib, "loads", lambda text: pytest.fail("parsed again"))
    first, second = parse_toml(text, "f.toml", SceneError), parse_toml(text, "f.toml", SceneError)
    assert _typed(first) == _typed(second) == expected
    first.clear()   # each call gets its own objects: a caller may change what it got
    assert _typed(parse_toml(text, "f.toml", SceneError)) == expected


def test_project_files_are_there():
    names = {path.name for path in FILES}
    assert {"bench-torus.toml", "engines.toml"} <= names


def test_another_text_is_parsed_for_itself(cache_root):
    parse_toml("a = 1\n", "f.toml", SceneError)
    assert parse_toml("a = 2\n", "f.toml", SceneError) == {"a": 2}


@pytest.mark.parametrize("entry", [b"", b"garbage", None, "other"])
def test_a_damaged_or_foreign_entry_is_parsed_again(cache_root, entry):
    import marshal

    text = "a = 1\n[b]\nc = [1, 2]\n"
    parse_toml(text, "f.toml", SceneError)
    path = next((cache_root / "toml").glob("*.marshal"))
    if entry is None:
        entry = marshal.dumps([text])                      # not the entry's shape
    elif entry == "other":
        entry = marshal.dumps(("a = 9\n", {"a": 9}))       # another text's parse under this name
    path.write_bytes(entry)
    assert parse_toml(text, "f.toml", SceneError) == {"a": 1, "b": {"c": [1, 2]}}


def test_dates_are_parsed_each_time(cache_root):
    text = "when = 1979-05-27T07:32:00Z\nday = 2026-12-17\n"
    assert parse_toml(text, "f.toml", SceneError) == tomllib.loads(text)
    assert not list((cache_root / "toml").glob("*.marshal"))


def test_text_that_is_not_toml_is_refused_by_name_and_not_kept(cache_root):
    with pytest.raises(SceneError, match=r"^s\.toml: not valid TOML: .*line 1"):
        parse_toml("[camera\n", "s.toml", SceneError)
    assert not (cache_root / "toml").exists() or not list((cache_root / "toml").iterdir())


def test_a_kept_parse_is_touched_as_used(cache_root):
    """The entries are pruned least recently used first: reading one is using it."""
    import os

    parse_toml("a = 1\n", "f.toml", SceneError)
    path = next((cache_root / "toml").glob("*.marshal"))
    os.utime(path, (1, 1))
    parse_toml("a = 1\n", "f.toml", SceneError)
    assert path.stat().st_mtime > 1
