"""The on-disk cache: arrays stored by the digest of what they were made from, bounded in size.

Everything lives under one root, ``$GBUMP_CACHE`` or ``~/.cache/gbump``, one
folder per kind (``assets``, ``streams``, ``verilator``, ``gates``). An entry
is an uncompressed ``.npz`` named by its key, written atomically; a read
touches it, and a write that takes a kind past its limit removes the least
recently used entries. A damaged or unreadable entry counts as missing: the
cache can only save work, never change a result.
"""

from __future__ import annotations

import hashlib
import os
import zipfile
from pathlib import Path

from gbump.model.errors import GbumpError
from gbump.model.files import atomic_path

__all__ = ["cache_root", "cache_dir", "digest", "DiskCache"]


def cache_root() -> Path:
    """``$GBUMP_CACHE``, or ``~/.cache/gbump``."""
    base = os.environ.get("GBUMP_CACHE")
    return Path(base) if base else Path.home() / ".cache" / "gbump"


def cache_dir(kind: str) -> Path:
    return cache_root() / kind


def digest(*parts) -> str:
    """A key from arrays, bytes and anything with a stable ``repr`` (shapes and dtypes included)."""
    import numpy as np   # here: the command's head start reads the cache before NumPy loads

    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, np.ndarray):
            h.update(repr((part.dtype.str, part.shape)).encode())
            h.update(np.ascontiguousarray(part).data)
        elif isinstance(part, bytes):
            h.update(part)
        else:
            h.update(repr(part).encode())
        h.update(b"\0")
    return h.hexdigest()


class DiskCache:
    """One kind's entries: ``load(key)`` gives a dict of arrays or None, ``store(key, arrays)``.

    A kind whose entries are files of its own making (``suffix``) writes them at
    :meth:`path` itself and calls :meth:`prune`.
    """

    def __init__(self, kind: str, limit_bytes: int, suffix: str = ".npz"):
        self.kind, self.limit, self.suffix = kind, limit_bytes, suffix

    @property
    def folder(self) -> Path:
        return cache_dir(self.kind)

    def path(self, key: str) -> Path:
        return self.folder / f"{key}{self.suffix}"

    def load(self, key: str, names=None) -> dict | None:
        """The entry's arrays (only ``names``, when given: each must be there), or None."""
        import numpy as np

        path = self.path(key)
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in (data.files if names is None else names)}
            os.utime(path)
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile):
            return None
        return arrays

    def store(self, key: str, arrays: dict) -> None:
        """Write the entry; a cache that cannot be written is left alone (the work is only redone)."""
        import numpy as np

        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            with atomic_path(self.path(key)) as tmp:
                np.savez(tmp, **arrays)
            self.prune()
        except (OSError, GbumpError):   # a full or read-only disk must not fail a render
            return

    def prune(self) -> None:
        """Remove the least recently used entries until the kind is within its limit."""
        entries = []
        for path in self.folder.glob(f"*{self.suffix}"):
            try:
                stat = path.stat()
            except OSError:
                continue
            entries.append((stat.st_mtime, stat.st_size, path))
        total = sum(size for _, size, _ in entries)
        for _, size, path in sorted(entries):
            if total <= self.limit:
                break
            path.unlink(missing_ok=True)
            total -= size
