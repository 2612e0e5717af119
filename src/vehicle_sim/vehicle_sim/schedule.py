"""The lane change's schedule, as both traffic engines keep it (vehicle_sim.run, vehicle_sim.sumo_backend)."""

from __future__ import annotations


class LaneChangeSchedule:
    """Time since t0 and AV_LC's stage: on its own model until t_start, from outside in stage 2,
    on its own model again once `finished` (arrived). The engine sets t0, dt and steps_done."""

    t0: float
    dt: float
    steps_done: int = 0
    t_start: float | None = None  # set when a lane change is scheduled
    finished: bool = False  # AV_LC arrived and follows on its own model

    @property
    def t(self) -> float:
        return self.t0 + self.steps_done * self.dt

    def schedule_lane_change(self, t_start: float) -> None:
        self.t_start = t_start

    def in_stage2(self, t: float | None = None) -> bool:
        """Whether AV_LC's motion comes from outside at time t (default: now)."""
        t = self.t if t is None else t
        return self.t_start is not None and t >= self.t_start - 1e-9 and not self.finished

    def _drop_schedule(self) -> None:
        """Cancel a lane change that has not started (one that has is aborted, not cancelled)."""
        if self.in_stage2():
            raise ValueError(f"AV_LC's lane change started at {self.t_start:.2f} s: abort it, not cancel")
        self.t_start = None
