"""Hard and emergency braking events (the physical bound of kernels.bounded, made visible).

Two kinds, after SUMO's vType attributes: **hard** braking while the applied deceleration
exceeds `hard_braking_decel` (SUMO's `decel`, 4.5 m/s^2 for a passenger car), and
**emergency** braking while the model demands more than `emergency_decel` (SUMO's
`emergencyDecel`, 9 m/s^2) and is clipped to it. An event is one episode: it starts at the
first step the condition holds and lasts while it holds; it keeps the most negative demand.

The simulator feeds a `BrakingMonitor` every step with the demands it computed; a recorded
log has only the applied accelerations, so there an emergency is a step held at the bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HARD, EMERGENCY = "hard", "emergency"
AT_BOUND = 1e-9  # m/s^2: an applied deceleration this close to emergency_decel was clipped


@dataclass
class BrakingEvent:
    kind: str  # HARD or EMERGENCY
    vehicle_id: int
    t_start: float  # s, first step of the episode
    t_end: float  # s, last step of the episode
    peak_demand: float  # m/s^2, most negative acceleration the model asked for (a log: applied)
    demand_known: bool = True  # False for events read from a log, which holds applied values only

    def describe(self) -> str:
        what = "demanded" if self.demand_known else "applied (a log holds no demand)"
        return (
            f"{self.kind} braking of vehicle {self.vehicle_id} at t = {self.t_start:.1f}-{self.t_end:.1f} s: "
            f"{what} {self.peak_demand:.2f} m/s^2"
        )


class BrakingMonitor:
    """Episodes of hard and emergency braking over the steps it is fed, per vehicle column."""

    def __init__(self, ids, modelled, hard_braking_decel, emergency_decel):
        self.ids = np.asarray(ids)
        self.modelled = np.asarray(modelled, dtype=bool)  # only car-following vehicles are judged
        self.hard = np.asarray(hard_braking_decel, float)
        self.emergency = np.asarray(emergency_decel, float)
        self.events: list[BrakingEvent] = []
        self._open: dict[tuple[str, int], BrakingEvent] = {}

    def update(self, t: float, applied: np.ndarray, demand: np.ndarray | None = None) -> None:
        """One step's applied accelerations and, where known, the models' demands (n,)."""
        applied = np.asarray(applied, float)
        known = demand is not None
        if demand is None:
            emergency = applied <= -self.emergency + AT_BOUND
            demand = applied
        else:
            demand = np.asarray(demand, float)
            emergency = demand < -self.emergency
        for kind, mask in ((HARD, applied < -self.hard), (EMERGENCY, emergency)):
            mask = mask & self.modelled
            for column in np.flatnonzero(mask):
                key = (kind, int(column))
                event = self._open.get(key)
                if event is None:
                    event = BrakingEvent(kind, int(self.ids[column]), t, t, float(demand[column]), known)
                    self._open[key] = event
                    self.events.append(event)
                event.t_end, event.peak_demand = t, min(event.peak_demand, float(demand[column]))
            for key in [k for k in self._open if k[0] == kind and not mask[k[1]]]:
                del self._open[key]

    def count(self, kind: str) -> int:
        return sum(event.kind == kind for event in self.events)


def events_from_arrays(t, accel, ids, modelled, hard_braking_decel, emergency_decel) -> list[BrakingEvent]:
    """The events of recorded applied accelerations `accel` (k, n) at times `t` (k,); NaN rows skipped."""
    monitor = BrakingMonitor(ids, modelled, hard_braking_decel, emergency_decel)
    for row in range(len(t)):
        monitor.update(float(t[row]), np.nan_to_num(accel[row], nan=0.0))
    return monitor.events
