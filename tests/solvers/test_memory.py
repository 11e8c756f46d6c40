"""Keeping freed memory (gridshell.solvers.memory): applied on glibc, refused elsewhere and on
request; the solver's allocations then reuse the heap instead of faulting in new pages."""

import platform
import resource

import numpy as np
import pytest

from gridshell.solvers import memory

glibc = pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc malloc only")


@glibc
def test_applied_on_glibc_and_freed_arrays_are_reused_without_page_faults(monkeypatch):
    monkeypatch.delenv(memory.OPT_OUT, raising=False)
    assert memory.keep_freed_memory()
    for size in (1 << 20, 4 << 20, 16 << 20):  # warm: the heap grows to hold them once
        np.ones(size // 8)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(20):
        for size in (1 << 20, 4 << 20, 16 << 20):
            np.ones(size // 8)  # allocated, written and freed
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    assert faults < 100  # afresh each time, these would be about 20 * 5376 pages


def test_the_system_defaults_stay_on_request_or_without_glibc(monkeypatch):
    monkeypatch.setenv(memory.OPT_OUT, "1")
    assert not memory.keep_freed_memory()
    monkeypatch.delenv(memory.OPT_OUT)
    monkeypatch.setattr(platform, "libc_ver", lambda: ("musl", "1.2"))
    assert not memory.keep_freed_memory()
