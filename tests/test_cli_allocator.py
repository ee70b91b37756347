"""The command's allocator setting: large arrays come from the heap, so freed memory is reused."""

import subprocess
import sys

import pytest

CHILD = r"""
import numpy as np
from gbump.allocator import keep_freed_memory
took = keep_freed_memory() if ARG else False
block = np.ones(1 << 25)   # 256 MB
at = block.ctypes.data
for line in open("/proc/self/maps"):
    span, rest = line.split(" ", 1)
    low, high = (int(v, 16) for v in span.split("-"))
    if low <= at < high:
        print(took, rest.split()[-1] == "[heap]")
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc and /proc")
@pytest.mark.parametrize("setting", [True, False])
def test_large_arrays_come_from_the_heap_only_with_the_setting(setting):
    out = subprocess.run([sys.executable, "-c", CHILD.replace("ARG", str(setting))],
                         capture_output=True, text=True, check=True).stdout.split()
    assert out == [str(setting), str(setting)]
