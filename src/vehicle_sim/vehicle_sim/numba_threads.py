"""The threads of the compiled kernels that run in parallel (numba's prange).

Campaigns fork worker processes after the parent has planned; GNU OpenMP, the layer numba
picks first where it is installed, aborts a forked child that uses it. numba's own
`workqueue` layer is fork-safe (not safe to call from two Python threads at once, which
nothing here does). Each parallel kernel's module calls `use_fork_safe_threads` before its
first use. The kernels give the same bits on any number of threads (tested).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numba
from numba import config

THREADING_LAYER = "workqueue"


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
