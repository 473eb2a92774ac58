"""Keeping freed memory in the process (``wagdat.memory``)."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

# A decoder-like pass straight through glibc's malloc: eight 2 MB blocks alive at once (the size of a GRU state
# of ~1200 rows), written, then all freed; the next pass allocates them again. Through ctypes, so no other
# allocator (torch's, Python's) adds allocations of its own.
SCRIPT = """
import ctypes, resource, sys
from wagdat.memory import retain_freed_memory
took = retain_freed_memory() if sys.argv[1] == "retain" else None
libc = ctypes.CDLL(None)
libc.malloc.restype = ctypes.c_void_p
libc.malloc.argtypes = [ctypes.c_size_t]
libc.free.argtypes = [ctypes.c_void_p]
sizes = [2 << 20] * 8

def one_pass():
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    blocks = [libc.malloc(s) for s in sizes]
    for p, s in zip(blocks, sizes):
        ctypes.memset(p, 1, s)
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    for p in blocks:
        libc.free(p)
    return faults

print(took, *[one_pass() for _ in range(6)])
"""


def _faults(mode: str) -> tuple[str, list[int]]:
    out = subprocess.run([sys.executable, "-c", SCRIPT, mode], check=True, capture_output=True, text=True).stdout
    took, *faults = out.split()
    return took, [int(f) for f in faults]


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="the thresholds are glibc's; elsewhere a no-op")
def test_retained_memory_takes_no_page_faults_on_repeated_allocations() -> None:
    """A pass's blocks are freed together and the next pass allocates them again: with glibc's adaptive
    thresholds the freed top of the heap goes back to the system and returns as fresh pages on every pass (~4,000
    faults for 16 MB); with the thresholds fixed, only the first pass takes them and the pages are reused."""
    took, retained = _faults("retain")
    assert took == "True"
    assert retained[0] > 2000 and max(retained[1:]) < 50, retained
    took, default = _faults("default")
    assert took == "None"
    assert min(default[1:]) > 2000, default  # what the setting prevents, so the test can tell the two apart
