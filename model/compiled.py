"""The model's compiled fast paths: C sources built on first use, loaded with ctypes.

A :class:`Kernel` names a C source file beside the module that uses it and
the one function it exports, which takes a pointer to a struct. The source
is compiled by the system's C compiler (``$CC``, else ``cc``) into the cache
(``gbump.model.cache``, kind ``kernels``), named by the digest of the
source, the flags, the compiler and the processor, and loaded once per process; without a
compiler, or if the build fails, :meth:`Kernel.entry` is None and the caller
takes its NumPy path, which gives the same result. ctypes releases the GIL
during the call, so the pool's threads run kernels side by side.

Every kernel is a fast path proven equal to the NumPy code it replaces by
tests; the flags keep the arithmetic NumPy's: ``-fwrapv`` (signed integers
wrap as int64 arrays do) and ``-ffp-contract=off`` (no fused multiply-adds:
each float operation rounds as NumPy's does; without ``-ffast-math`` the
compiler reorders no float operation, so ``-O3``'s vector code rounds as
the scalar code does). ``-march=native`` builds for this machine's
processor, so the processor's name and features are part of the digest: a
cache shared with another kind of machine builds its own.
"""

from __future__ import annotations

import ctypes
import functools
import os
import shutil
import threading
from pathlib import Path

from gbump.model import cache

__all__ = ["Kernel", "FLAGS", "processor", "platform_libc"]

FLAGS = ("-O3", "-march=native", "-std=c99", "-fPIC", "-shared", "-fwrapv", "-ffp-contract=off")


class Kernel:
    """The C function ``entry`` of ``source``, called as ``entry(ctypes.byref(struct))``."""

    def __init__(self, source: Path, entry: str, struct):
        self.source, self.name, self.struct = Path(source), entry, struct
        self._function = None
        self._tried = False
        self._lock = threading.Lock()

    def entry(self):
        """The loaded function, or None (no compiler, or the build failed)."""
        with self._lock:
            if not self._tried:
                self._tried = True
                path = self._build()
                if path is not None:
                    try:
                        function = getattr(ctypes.CDLL(str(path)), self.name)
                        function.argtypes = [ctypes.POINTER(self.struct)]
                        function.restype = ctypes.c_int
                        self._function = function
                    except (OSError, AttributeError):
                        pass
            return self._function

    def _build(self) -> Path | None:
        compiler = os.environ.get("CC") or "cc"
        if shutil.which(compiler) is None:
            return None
        key = cache.digest(self.source.read_bytes(), FLAGS, compiler, processor())[:16]
        folder = cache.cache_dir("kernels")
        target = folder / f"{self.source.stem}-{key}.so"
        if target.is_file():
            return target
        import subprocess   # here: a process whose kernels are built already starts without it
        import tempfile

        try:
            folder.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(prefix=f".{self.source.stem}-", suffix=".so", dir=folder)
            os.close(fd)
            done = subprocess.run([compiler, *FLAGS, "-o", name, str(self.source)], capture_output=True, timeout=120)
            if done.returncode != 0:
                os.unlink(name)
                return None
            os.replace(name, target)   # atomic: a process that builds at the same time loads a whole file
        except (OSError, subprocess.SubprocessError):
            return None
        return target


@functools.cache
def processor() -> str:
    """This machine's processor, as ``-march=native`` (and NumPy's BLAS, which picks its kernels by
    it) sees it: its name and feature flags."""
    try:
        with open("/proc/cpuinfo") as f:
            lines = [line for line in f if line.startswith(("model name", "flags", "Features", "CPU part"))]
        return "".join(dict.fromkeys(lines))
    except OSError:
        import platform

        return f"{platform.machine()} {platform.processor()}"


def platform_libc() -> str:
    """The C library's name and version ("glibc 2.36"), or "" where the system does not say."""
    try:
        return os.confstr("CS_GNU_LIBC_VERSION") or ""
    except (ValueError, OSError, AttributeError):
        return ""
