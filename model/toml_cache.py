"""TOML texts parsed once: ``tomllib.loads`` of a text, kept on disk beside the text itself.

Every command parses the same few files (``engines.toml``, the scene's, a
configuration): here the parser and the modules it loads took 6.5 to 8.2 ms
of each start-up, and its parse of ``engines.toml`` and the benchmark's scene
2.2 ms more. An entry, under the cache root's ``toml`` folder and named by
the text's digest, holds the text and what the parser made of it in
``marshal``'s format, which reads back with no module to load: the two
files' entries take 0.6 to 0.7 ms. It is used only for a text equal to the
one it holds, so it can only save the parse: a damaged entry is parsed again,
and a text with dates and times (which ``marshal`` cannot hold) is parsed each
time. ``tests/test_toml_cache.py`` holds the entries to the parser.
"""

from __future__ import annotations

import marshal

from gbump.model import cache

__all__ = ["parse_toml"]

_PARSED = cache.DiskCache("toml", 4 << 20, suffix=".marshal")


def parse_toml(text: str, source: str, error: type[Exception]) -> dict:
    """``tomllib.loads(text)``; text that is not TOML raises ``error("<source>: not valid TOML: …")``."""
    key = cache.digest(text)
    path = _PARSED.path(key)
    try:
        held, data = marshal.loads(path.read_bytes())
        if held == text and isinstance(data, dict):
            return data
    except (OSError, EOFError, ValueError, TypeError):
        pass   # no entry, or not one this module wrote: parse
    import tomllib   # here: a warm command loads neither the parser nor its modules

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise error(f"{source}: not valid TOML: {e}") from None
    _store(path, text, data)
    return data


def _store(path, text: str, data: dict) -> None:
    """Keep ``data`` for ``text``; a cache that cannot be written, or data with dates, is left out."""
    from gbump.model.errors import GbumpError
    from gbump.model.files import atomic_path

    try:
        entry = marshal.dumps((text, data))
    except ValueError:
        return   # dates and times: the parse is made each time
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            tmp.write_bytes(entry)
        _PARSED.prune()
    except (OSError, GbumpError):
        return
