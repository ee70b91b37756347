"""The process's C allocator set for arrays of millions of elements.

glibc's malloc serves each block larger than 32 MB with a mapping of its
own, and unmaps it when the block is freed. A NumPy temporary of a 4096² map
or an 8192² frame is such a block, so each one pays the kernel's page faults
anew, time that can match the arithmetic done in it (docs/benchmarks.md).
Served from the heap, which keeps freed memory for the next block, they pay
once. The bytes computed are the same; the process keeps its peak memory
mapped until it ends, which a command does soon.
"""

from __future__ import annotations

import ctypes

# From glibc's <malloc.h>.
_M_TRIM_THRESHOLD = -1
_M_MMAP_MAX = -4
# The most of free memory at the heap's top that free() keeps rather than returns to the system.
_KEEP = 2 ** 31 - 1


def keep_freed_memory() -> bool:
    """Have glibc's malloc serve every block from its heap and keep what is freed; whether it
    took the setting (another C library keeps its own policy)."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    return bool(mallopt(_M_MMAP_MAX, 0)) and bool(mallopt(_M_TRIM_THRESHOLD, _KEEP))
