"""Every file the project writes: a temporary file beside the target, flushed, checked, renamed over it.

A failure at any step (a full disk, a file-size limit, a check that does
not hold, an interrupt) leaves the target as it was, byte for byte, removes
the temporary file and raises one ``GbumpError`` line naming the file. The
rename is atomic because the temporary file sits in the target's own folder.
Missing parent folders of an output are created; a folder given where a file
is wanted, or a file where a folder is wanted, is refused by name.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import sys
from pathlib import Path

from gbump.model.errors import GbumpError

__all__ = ["output_file", "output_folder", "atomic_path", "quiet_stderr", "short_write", "input_file", "write_bytes", "write_text", "write_json", "write_csv",
           "save_figure", "reason"]

# mkstemp makes 0600 files; an output gets the mode an ordinary open() would give it.
_UMASK = os.umask(0o022)
os.umask(_UMASK)
_MODE = 0o666 & ~_UMASK


def reason(e: OSError) -> str:
    """Why an ``OSError`` happened, in the user's terms."""
    if e.errno == errno.EFBIG:
        return "the file-size limit was reached (ulimit -f)"
    if e.errno == errno.ENOSPC:
        return "no space left on the device"
    return e.strerror or str(e)


def input_file(path, what: str, error=GbumpError, where: str | None = None) -> Path:
    """``path`` as an existing file to read; ``what`` names its kind ("scene file", "image").

    A folder or a missing file raises ``error`` naming the path (after ``where``, the key that named it).
    """
    path = Path(path)
    prefix = f"{where}: " if where else ""
    if path.is_dir():
        raise error(f"{prefix}{path}: is a folder, not a {what}")
    if not path.exists():
        raise error(f"{prefix}{path}: cannot read {what}: no such file")
    return path


def short_write(tmp: Path) -> str:
    """Why a library's write of ``tmp`` may have stopped short, for a library that does not say."""
    import resource

    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if limit != resource.RLIM_INFINITY and tmp.exists() and tmp.stat().st_size >= limit:
        return f"the file-size limit of {limit} bytes was reached (ulimit -f)"
    if os.statvfs(tmp.parent).f_bavail == 0:
        return "no space left on the device"
    return "the file is incomplete"


def _existing_ancestor(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path(".")


def output_folder(path, for_file=None) -> Path:
    """``path`` as a folder to write into (for the file ``for_file``), created with its parents if missing."""
    path = Path(path)
    ancestor = _existing_ancestor(path)
    if not ancestor.is_dir():
        named = for_file or path
        raise GbumpError(f"{named}: {ancestor} is a file, not a folder" if ancestor != named
                         else f"{named}: is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise GbumpError(f"{path}: cannot create the folder: {reason(e)}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise GbumpError(f"{path}: cannot write into this folder: permission denied")
    return path


def output_file(path) -> Path:
    """``path`` as a file to write: not a folder; its folder is created if missing."""
    path = Path(path)
    if path.is_dir():
        raise GbumpError(f"{path}: is a folder, not a file")
    output_folder(path.parent, for_file=path)
    return path


@contextlib.contextmanager
def atomic_path(path, check=None):
    """Yield a temporary path beside ``path`` with the same suffix, for the caller to write.

    When the block ends without an error, the temporary file is flushed to
    the disk, ``check(temporary_path)`` runs if given (it raises to refuse
    the file), and the file is renamed over ``path``.
    """
    import tempfile   # here: with the random module it loads, it would cost every start-up

    target = output_file(path)
    try:
        fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent)
    except OSError as e:
        raise GbumpError(f"{target}: cannot write: {reason(e)}") from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        if check is not None:
            check(tmp)
        os.chmod(tmp, _MODE)
        os.replace(tmp, target)
    except OSError as e:
        raise GbumpError(f"{target}: cannot write: {reason(e)}") from None
    finally:
        tmp.unlink(missing_ok=True)


@contextlib.contextmanager
def quiet_stderr():
    """Silence what C libraries print on the process's stderr (libpng's complaints) inside this block.

    Their failures reach the user as the caller's own one-line error instead.
    """
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically, checked by reading it back."""
    def same(tmp):
        if tmp.read_bytes() != data:
            raise GbumpError(f"{path}: cannot write: the file read back differs from what was written")

    with atomic_path(path, same) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
    return Path(path)


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def write_json(path, document, indent: int = 2) -> Path:
    """Write ``document`` as JSON with a final newline to ``path`` atomically."""
    import json   # here, as csv below: few commands write either, and every one starts up

    return write_text(path, json.dumps(document, indent=indent) + "\n")


def write_csv(path, rows, fieldnames) -> Path:
    """Write ``rows`` (dicts) under the header ``fieldnames`` as CSV to ``path`` atomically."""
    import csv

    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=list(fieldnames))
    writer.writeheader()
    writer.writerows(rows)
    return write_text(path, text.getvalue())


def save_figure(path, figure, **savefig) -> Path:
    """Save a Matplotlib ``figure`` to ``path`` atomically (the format follows the suffix)."""
    def nonempty(tmp):
        if tmp.stat().st_size == 0:
            raise GbumpError(f"{path}: cannot write the plot: the file is empty")

    with atomic_path(path, nonempty) as tmp:
        figure.savefig(tmp, **savefig)
    return Path(path)
