"""The threads of the compiled kernels that run in parallel (numba's prange).

Intel TBB (the `tbb` package, pinned): thread-safe and fork-safe. GNU OpenMP, the layer
numba picks first where it is installed, aborts a forked child of a process that used it
(campaigns fork their workers after the parent planned), and numba's own `workqueue`,
fork-safe too, costs about 40 % more per evaluation of a population here. Each parallel
kernel's module calls `use_fork_safe_threads` before its first use. The kernels give the
same bits on any number of threads (tested).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numba
from numba import config

THREADING_LAYER = "tbb"


def use_fork_safe_threads() -> None:
    config.THREADING_LAYER = THREADING_LAYER


@contextmanager
def threads(count: int) -> Iterator[None]:
    """The parallel kernels on `count` threads within the block."""
    before = numba.get_num_threads()
    numba.set_num_threads(count)
    try:
        yield
    finally:
        numba.set_num_threads(before)
