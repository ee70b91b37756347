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
    entry = _PARSED.read(key)
    if entry is not None:
        try:
            held, data = marshal.loads(entry)
            if held == text and isinstance(data, dict):
                return data
        except (EOFError, ValueError, TypeError):
            pass   # not an entry this module wrote: parse
    import tomllib   # here: a warm command loads neither the parser nor its modules

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise error(f"{source}: not valid TOML: {e}") from None
    try:
        entry = marshal.dumps((text, data))
    except ValueError:
        return data   # dates and times, which marshal cannot hold: parsed each time
    _PARSED.write(key, lambda f: f.write(entry))
    return data
