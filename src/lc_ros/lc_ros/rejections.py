"""Rate-limited logging of rejected messages: a flood of bad input must not flood the log.

Each cause (a short, stable label such as "plan: non-finite t0") is logged the first time
it happens and then at every power of ten of its count, with the count; `summary()` gives
every cause's total, which a node logs when it stops.
"""

from __future__ import annotations

import re
from collections.abc import Callable

_NUMBER = re.compile(r"(?<![A-Za-z_\d.])[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|\b(nan|inf)\b")  # not t0's 0


def kind_of(text: str) -> str:
    """A cause from an error text: its numbers as N, so that "vehicle 7 ..." and "vehicle 9 ..."
    count as one cause and a flood of distinct values cannot flood the log."""
    return _NUMBER.sub("N", text)


class Rejections:
    """Counts rejected messages per cause and logs them through `warn` sparingly."""

    def __init__(self, warn: Callable[[str], None]):
        self.warn = warn
        self.counts: dict[str, int] = {}

    def reject(self, cause: str, detail: str = "") -> None:
        """Count one rejected message of `cause`; log at counts 1, 10, 100, ..."""
        count = self.counts.get(cause, 0) + 1
        self.counts[cause] = count
        if count == 1 or _power_of_ten(count):
            suffix = f" ({detail})" if detail else ""
            times = "" if count == 1 else f" [{count} so far]"
            self.warn(f"ignored {cause}{suffix}{times}")

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def summary(self) -> str:
        return ", ".join(f"{cause}: {count}" for cause, count in self.counts.items()) or "none"


def _power_of_ten(count: int) -> bool:
    while count % 10 == 0:
        count //= 10
    return count == 1
