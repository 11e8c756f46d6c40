"""Keep freed memory for reuse: glibc malloc settings for a process that solves.

A solve allocates and frees arrays of a few MB many times (Hessian bands, their factors and
shifted copies: the 26-rod grid's band at 4 edges per cell is 4 MB). With glibc's defaults,
memory freed at the top of the heap is given back to the system, and arrays above the
(adaptive) mmap threshold are mapped afresh, so the next solve touches new pages and the
kernel zero-fills every one of them: about 4700 page faults, 10-15 % of a 26-rod solve at 4
edges per cell, depending on what the process ran before. With the settings below, freed
memory stays in the heap and is reused: no page faults after the first solve. The process
keeps its peak heap (its largest resident size does not grow), and the arithmetic is untouched.

Applied when :mod:`gridshell.solvers` is imported, so every process that solves (the CLI, the
workflow's jobs and their simulation workers, the benchmarks) runs with it. Elsewhere than
glibc, or with ``GRIDSHELL_SYSTEM_MALLOC=1`` in the environment, nothing is changed.
"""

from __future__ import annotations

import ctypes
import os
import platform

#: mallopt parameters (glibc malloc.h) and the values set: arrays up to 32 MiB come from the
#: heap, which is trimmed only when 512 MiB are free at its top, and grows 64 MiB at a time.
SETTINGS = {
    "M_MMAP_THRESHOLD": (-3, 32 << 20),
    "M_TRIM_THRESHOLD": (-1, 512 << 20),
    "M_TOP_PAD": (-2, 64 << 20),
}
OPT_OUT = "GRIDSHELL_SYSTEM_MALLOC"


def keep_freed_memory() -> bool:
    """Apply :data:`SETTINGS` to this process's glibc malloc; True when applied, False when
    the C library is not glibc or ``GRIDSHELL_SYSTEM_MALLOC=1`` asks for the defaults."""
    if os.environ.get(OPT_OUT) == "1" or platform.libc_ver()[0] != "glibc":
        return False
    mallopt = ctypes.CDLL(None).mallopt
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return all(mallopt(param, value) == 1 for param, value in SETTINGS.values())
