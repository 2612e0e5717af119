"""Where a run's wall time goes: time accumulated per named phase.

The simulator node laps one of these as it publishes, waits for the plan, waits for the
tracker's commands and steps the traffic, so that its real-time factor comes with the
reason for it (logged, written to its timing file, reported by the demo and `bench graph`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

# the simulator node's phases: publishing clock, state, markers and requests; waiting for
# the plan; waiting for the tracker's command; stepping the traffic (and spinning)
PUBLISHING, WAITING_FOR_PLAN, WAITING_FOR_COMMAND, STEPPING = "publishing", "plan wait", "command wait", "stepping"
SIMULATOR_PHASES = (WAITING_FOR_PLAN, WAITING_FOR_COMMAND, PUBLISHING, STEPPING)


@dataclass
class PhaseTimer:
    """Wall time (s) and number of laps per phase, in the order the phases first occurred."""

    seconds: dict[str, float] = field(default_factory=dict)
    laps: dict[str, int] = field(default_factory=dict)
    clock: Callable[[], float] = field(default=time.perf_counter, repr=False)  # s; tests drive their own
    _start: float = field(default=0.0, repr=False)
    _last: float = field(default=0.0, repr=False)

    def __post_init__(self) -> None:
        self._start = self._last = self.clock()

    def restart(self) -> None:
        """Count from now: forget what has passed (e.g. the wait for subscribers)."""
        self._start = self._last = self.clock()

    def elapsed(self) -> float:
        """Wall time (s) since creation or the last restart, lapped or not."""
        return self.clock() - self._start

    def lap(self, phase: str) -> None:
        """Charge the time since the previous lap (or restart) to `phase`."""
        now = self.clock()
        self.seconds[phase] = self.seconds.get(phase, 0.0) + now - self._last
        self.laps[phase] = self.laps.get(phase, 0) + 1
        self._last = now

    @property
    def total(self) -> float:
        return sum(self.seconds.values())

    def summary(self) -> str:
        """One line: each phase's seconds, and its milliseconds per lap where it ran more than once."""
        parts = []
        for phase, seconds in self.seconds.items():
            laps = self.laps[phase]
            per_lap = f" ({1e3 * seconds / laps:.2f} ms x {laps})" if laps > 1 else ""
            parts.append(f"{phase} {seconds:.3f} s{per_lap}")
        return ", ".join(parts)

    def as_dict(self) -> dict:
        return {"seconds": dict(self.seconds), "laps": dict(self.laps)}
