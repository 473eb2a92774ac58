"""Keeping freed memory in the process (``wagdat.memory``)."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

SCRIPT = """
import resource, sys
import torch
from wagdat.memory import retain_freed_memory
took = retain_freed_memory() if sys.argv[1] == "retain" else None
w = torch.randn(128, 384)

def one_pass():  # a decoder-like pass: several ~2 MB states alive at once, then all freed
    states = [torch.randn(rows, 128) @ w for rows in (800, 960, 1184, 1600, 1184, 960)]
    return sum(float(s[0, 0]) for s in states)

for _ in range(5):
    one_pass()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    one_pass()
print(took, resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _faults(mode: str) -> tuple[str, int]:
    out = subprocess.run([sys.executable, "-c", SCRIPT, mode], check=True, capture_output=True, text=True).stdout
    took, faults = out.split()
    return took, int(faults)


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="the thresholds are glibc's; elsewhere a no-op")
def test_retained_memory_takes_no_page_faults_on_repeated_allocations() -> None:
    """A pass's tensors are freed together and the next pass allocates them again: with glibc's adaptive
    thresholds the freed top of the heap goes back to the system and returns as fresh pages; with the thresholds
    fixed, the pages are reused."""
    # glibc's adaptive thresholds took 208-8640 faults over these 20 passes here (from run to run); fixed, none in
    # most runs, but the host's own memory reclaim can page out what the process keeps (828 faults in one run of
    # five, session 20), so the fewest of three runs is what the setting is judged by.
    runs = [_faults("retain") for _ in range(3)]
    assert all(took == "True" for took, _ in runs)
    retained = min(faults for _, faults in runs)
    assert retained < 50, runs
