"""A fixed plain-Python workload: how fast this machine is, beside every timing the project prints."""

from __future__ import annotations

import time

CPU_REFERENCE_LOOPS = 2_000_000  # a fixed plain-Python workload, about 0.1-0.2 s here


def cpu_reference() -> float:
    """Seconds a fixed plain-Python loop takes (best of 3): how fast this machine is right now.

    This VM's speed moves by a third within minutes (other guests); printed beside the
    real-time factors so that runs from different moments can be compared."""
    times = []
    for _ in range(3):
        started = time.perf_counter()
        total = 0
        for i in range(CPU_REFERENCE_LOOPS):
            total += i * i
        times.append(time.perf_counter() - started)
    return min(times)
