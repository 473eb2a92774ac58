"""Keeping freed memory in the process (glibc's malloc), so that inference does not page-fault on every pass.

A forward pass allocates tensors of megabytes (the decoder's states over all candidates, the gates of each GRU
step) and frees them again. glibc serves such sizes with ``mmap`` or from the heap's top, and returns them to the
operating system when freed (its thresholds adapt, but a pass's changing shapes keep crossing them); the next pass
then touches fresh pages, each a page fault that the kernel must zero. Measured on the shipped model (20 test
scenes, one thread, ``resource.getrusage``): 258-1754 minor page faults per scene with glibc's defaults, 0-11
with ``retain_freed_memory`` (RESULTS.md, "Service": "Page faults"). The service calls it on its inference thread.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging

logger = logging.getLogger(__name__)

# mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_BYTES = 32 << 20  # allocations below this come from the heap (glibc's ceiling on 64-bit systems)
TRIM_THRESHOLD_BYTES = 1 << 30  # free memory at the heap's top kept before it goes back to the system


def retain_freed_memory() -> bool:
    """Fix glibc's mmap and trim thresholds high for this process (they stop adapting): freed tensors stay in the
    heap for the next pass instead of going back to the system. The process keeps its peak heap.

    Returns:
        Whether it took effect (False where the C library is not glibc, e.g. macOS or musl: nothing changes).
    """
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    ok = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES))  # 0: refused
    ok = bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)) and ok
    if not ok:
        logger.debug("mallopt refused the thresholds; freed memory goes back to the system as before")
    return ok
