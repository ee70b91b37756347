"""The on-disk cache: arrays stored by the digest of what they were made from, bounded in size.

Everything lives under one root, ``$GBUMP_CACHE`` or ``~/.cache/gbump``, one
folder per kind (``assets``, ``streams``, ``verilator``, ``gates``). An entry
is one file named by its key, written atomically: NumPy's ``.npy`` records
(``numpy.lib.format``) one after the other, the entry's names first as one
array of strings, then each array in that order. Read from a file, a record
is one ``fromfile``; an ``.npz``'s members go through the zip reader and are
copied, which took two to five times as long (docs/benchmarks.md). A read
touches the entry, and a write that takes a kind past its limit removes the
least recently used files of its folder. A damaged or unreadable entry
counts as missing: the cache can only save work, never change a result.
"""

from __future__ import annotations

import hashlib
import os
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

    A kind whose entries are files of its own making (``suffix``) writes them with
    :meth:`write` and reads them with :meth:`read` (or from :meth:`path`).
    """

    def __init__(self, kind: str, limit_bytes: int, suffix: str = ".arrays"):
        self.kind, self.limit, self.suffix = kind, limit_bytes, suffix

    @property
    def folder(self) -> Path:
        return cache_dir(self.kind)

    def path(self, key: str) -> Path:
        return self.folder / f"{key}{self.suffix}"

    def load(self, key: str, names=None) -> dict | None:
        """The entry's arrays (only ``names``, when given: each must be there), or None."""
        from numpy.lib import format as npy   # here: the command's head start reads the cache before NumPy loads

        path = self.path(key)
        try:
            with open(path, "rb") as f:
                stored = [str(name) for name in npy.read_array(f, allow_pickle=False)]
                wanted = set(stored if names is None else names)
                if not wanted <= set(stored):
                    return None
                arrays = {}
                for name in stored:
                    if len(arrays) == len(wanted):
                        break   # the rest is not asked for
                    if name in wanted:
                        arrays[name] = npy.read_array(f, allow_pickle=False)
                    else:
                        _skip_record(f, npy)
                if names is None and f.read(1):
                    return None   # more than the entry's records: not a file this cache wrote
            os.utime(path)
        except (OSError, ValueError, EOFError):
            return None
        return arrays

    def read(self, key: str) -> bytes | None:
        """The bytes of an entry of the kind's own making, touched as used, or None."""
        path = self.path(key)
        try:
            data = path.read_bytes()
            os.utime(path)
        except OSError:
            return None
        return data

    def store(self, key: str, arrays: dict) -> None:
        """Write the entry's arrays (:meth:`write`)."""
        import numpy as np
        from numpy.lib import format as npy

        def fill(f):
            npy.write_array(f, np.array(list(arrays), dtype=str), allow_pickle=False)
            for array in arrays.values():
                npy.write_array(f, np.asanyarray(array), allow_pickle=False)

        self.write(key, fill)

    def write(self, key: str, fill) -> None:
        """Write the entry with ``fill(file)``, atomically, and prune the kind; a cache that cannot
        be written is left alone (the work is only redone)."""
        try:
            with atomic_path(self.path(key)) as tmp, open(tmp, "wb") as f:   # (its folder made if missing)
                fill(f)
            self.prune()
        except (OSError, GbumpError):   # a full or read-only disk must not fail a command
            return

    def prune(self) -> None:
        """Remove the least recently used files until the kind's folder is within its limit.

        Every file of the folder counts, entries of an earlier format among them, but for the
        hidden temporaries that writers (:func:`~gbump.model.files.atomic_path`) rename into place.
        """
        entries = []
        for path in self.folder.iterdir():
            if path.name.startswith("."):
                continue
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


def _skip_record(f, npy) -> None:
    """Seek past one ``.npy`` record without reading its data.

    ``write_array`` writes the 1.0 format unless a header is too long for it, and a header that
    long is one ``read_array`` refuses to read (``max_header_size``): so is it refused here.
    """
    if npy.read_magic(f) != (1, 0):
        raise ValueError("a record this cache cannot read")
    shape, _, dtype = npy.read_array_header_1_0(f)
    count = 1
    for side in shape:
        count *= side
    f.seek(count * dtype.itemsize, os.SEEK_CUR)
