"""Committed plans of other vehicles, as the RSU predicts them when it plans the next one.

The paper plans one lane change; an RSU that serves several must plan vehicle B in the world
that vehicle A's active plan makes. A `Commitment` is A's planned motion (stage 1, the
quintics, lane keeping at v_end after t_end) sampled on A's own grid, in road coordinates
(y of `vehicle_sim.road.lane_y`). `on_grid` puts it on B's planning grid and frame:

- B's collision check includes it (the `collision_committed` constraint, eq. 26's ellipses);
- if A enters B's target lane between the vehicle ahead of B's gap and B's first follower
  (`joins_gap`), that follower follows A from A's insertion on (the rearmost of the vehicles
  it may follow that have entered its lane), and A may be B's leader after B's insertion.

The traffic ahead of B in its own lane (a queue before a closure) is predicted with the scene
(`rsu_planner.state`) and enters B's collision check the same way, as lane keepers.

A commitment that enters B's target lane elsewhere (ahead of the gap's leader, or behind the
first follower) is in B's collision check only: the other target-lane vehicles' reactions to
it are not predicted (docs/PLANNER.md, "Many lane changes").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from vehicle_sim.road import lane_y


@dataclass(frozen=True)
class Commitment:
    """Vehicle `vehicle_id`'s planned motion at `t` (s): front bumper x, road y, heading, speed, acceleration."""

    vehicle_id: int
    revision: int
    target_lane: int
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    v: np.ndarray
    a: np.ndarray
    length: float
    width: float
    t_start: float  # its lane change's start and end (s)
    t_end: float
    t_insert: float  # from when it counts as in the target lane (the scenario's insertion rule; s)

    def merging_at(self, t: float) -> bool:
        """Whether its lane change is under way at t (from t_start to t_end)."""
        return self.t_start - 1e-9 <= t <= self.t_end + 1e-9


@dataclass(frozen=True)
class CommittedTrack:
    """A commitment on another vehicle's planning grid (K+1,) and lateral frame (0 = its origin lane)."""

    vehicle_id: int
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    v: np.ndarray
    a: np.ndarray
    length: float
    width: float
    k_insert: int  # first step in the target lane (K+1: not within the horizon)
    joins_gap: bool
    lane_keeper: bool = False  # traffic ahead in AV_LC's lane, predicted with the scene (not a plan)


def _lane_centres(lanes, lane_width: float) -> tuple[float, float]:
    """Road y (m) of the centres of (origin, target)."""
    origin, target = lane_y(np.asarray(lanes), lane_width)
    return float(origin), float(target)


def commitment_from_evaluation(state, evaluation, row: int, revision: int, joins: bool = True) -> Commitment:
    """Row `row` of an Evaluation made from PlanningState `state`, as a Commitment of AV_LC;
    `joins=False` for a motion that never enters the target lane (an abort's return)."""
    k_insert = int(evaluation.followers.k_insert[row]) if joins else state.steps + 1
    return commitment_from_motion(state, evaluation.motion, row, k_insert, revision)


def commitment_from_motion(state, motion, row: int, k_insert: int, revision: int) -> Commitment:
    """Row `row` of AV_LC's sampled Motion from PlanningState `state`, entering the target lane
    at step `k_insert` (K+1: never), as a Commitment."""
    y_origin, y_target = _lane_centres((state.origin_lane, state.target_lane), state.lane_width)
    scale = (y_target - y_origin) / state.lane_width  # road y per planner y: +1 or -1
    t = state.times
    k_start, k_end = int(motion.k_start[row]), int(motion.k_end[row])
    return Commitment(
        vehicle_id=state.av_lc_id,
        revision=int(revision),
        target_lane=state.target_lane,
        t=t,
        x=motion.x[row].copy(),
        y=y_origin + scale * motion.y[row],
        heading=scale * np.arctan2(motion.vy[row], motion.vx[row]),
        v=motion.vx[row].copy(),
        a=motion.ax[row].copy(),
        length=state.av_lc_length,
        width=state.av_lc_width,
        t_start=float(t[min(k_start, state.steps)]),
        t_end=float(t[min(k_end, state.steps)]),
        t_insert=float(t[k_insert]) if k_insert <= state.steps else np.inf,
    )


def on_grid(c: Commitment, times: np.ndarray, lanes, lane_width: float, leader_x, follower_x) -> CommittedTrack:
    """Commitment `c` at `times` (another plan's grid), in the frame of a lane change between
    `lanes` = (origin, target); `leader_x`, `follower_x` (K+1,): that plan's gap leader and its
    first follower as predicted without a lane change. After its last sample it keeps its speed."""
    y_origin, y_target = _lane_centres(lanes, lane_width)
    scale = lane_width / (y_target - y_origin)
    after = np.maximum(times - c.t[-1], 0.0)
    x = np.interp(times, c.t, c.x) + c.v[-1] * after
    y = (np.interp(times, c.t, c.y) - y_origin) * scale
    heading = np.interp(times, c.t, c.heading) * np.sign(scale)
    v = np.interp(times, c.t, c.v)
    a = np.where(after > 0, 0.0, np.interp(times, c.t, c.a))
    steps = times.size - 1
    dt = times[1] - times[0]
    k_insert = 0 if c.t_insert <= times[0] else int(np.ceil((c.t_insert - times[0]) / dt - 1e-9))
    k_insert = min(k_insert, steps + 1)
    joins = False
    if c.target_lane == lanes[1] and k_insert <= steps:
        joins = bool(follower_x[k_insert] < x[k_insert] < leader_x[k_insert])
    return CommittedTrack(c.vehicle_id, x, y, heading, v, a, c.length, c.width, k_insert, joins)
