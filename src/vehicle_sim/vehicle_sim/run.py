"""Run a scene to the end at full speed, recording every vehicle's trajectory.

AV_LC either keeps its lane on IDM (no plan: it stops behind the obstacles) or follows a
prescribed motion from t_start (the planner's quintic, or the tracker's closed loop),
given as a callable t -> (x, y, v, a) of its front bumper. The target-lane follower
starts to follow AV_LC by the scenario's insertion rule.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from vehicle_sim.parameters import AV, EXTERNAL
from vehicle_sim.platoon import start_history, step
from vehicle_sim.scenario import Scene

Motion = Callable[[float], tuple[float, float, float, float]]  # t -> x, y, v, a


@dataclass
class CollisionEvent:
    t: float
    follower_id: int
    leader_id: int


@dataclass
class Trajectories:
    """Sampled run: t (k,), x/v/a/jerk (k, n) for every vehicle, y for AV_LC (k,)."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    jerk: np.ndarray
    y_av_lc: np.ndarray
    insertion_time: float | None
    collisions: list[CollisionEvent] = field(default_factory=list)


def run_scene(
    scene: Scene,
    config: dict,
    t_end: float,
    motion: Motion | None = None,
    t_start: float | None = None,
    record_every: int = 1,
) -> Trajectories:
    """Simulate scene from t0 to t_end; AV_LC follows `motion` from `t_start` if given."""
    dt = config["dt"]
    lc = config["lane_change"]
    t0 = scene.state.t
    state = scene.state.copy()
    params = scene.params.subset(slice(None))
    params.model = params.model.copy()
    i = scene.av_lc
    params.model[i] = AV  # stage 1: AV_LC drives on IDM in its own lane
    leader = scene.leader.copy()
    history = start_history(state, params, leader, dt)
    steps = round((t_end - t0) / dt)
    rows = steps // record_every + 1
    n = state.x.shape[0]
    out = Trajectories(np.empty(rows), *(np.empty((rows, n)) for _ in range(4)), np.zeros(rows), None)
    y = 0.0
    inserted = False
    external = np.zeros(n)
    seen: set[tuple[int, int]] = set()

    def record(row: int) -> None:
        out.t[row] = state.t
        out.x[row], out.v[row], out.a[row], out.jerk[row] = state.x, state.v, state.a, state.jerk
        out.y_av_lc[row] = y

    record(0)
    for k in range(steps):
        t = t0 + k * dt
        stage2 = motion is not None and t_start is not None and t >= t_start - 1e-9
        if stage2 and params.model[i] != EXTERNAL:
            params.model[i] = EXTERNAL
        if not inserted and motion is not None and t_start is not None and _inserts(lc, t, t0, t_start, y):
            leader = scene.leaders_after_insertion()
            inserted = True
            out.insertion_time = t
        # a prescribed AV_LC's acceleration enters its follower's jerk: pass it on
        external[i] = state.a[i] if params.model[i] == EXTERNAL else 0.0
        state, collided = step(state, params, leader, history, dt, external)
        state.t = t0 + (k + 1) * dt
        if stage2 or (motion is not None and t_start is not None and state.t >= t_start - 1e-9):
            x_i, y, v_i, a_i = motion(state.t)
            state.x[i], state.v[i], state.a[i] = x_i, v_i, a_i
        for follower in np.flatnonzero(collided):
            pair = (int(scene.ids[follower]), int(scene.ids[leader[follower]]))
            if pair not in seen:
                seen.add(pair)
                out.collisions.append(CollisionEvent(state.t, *pair))
        if (k + 1) % record_every == 0:
            record((k + 1) // record_every)
    return out


def _inserts(lc: dict, t: float, t0: float, t_start: float, y: float) -> bool:
    rule = lc["insertion_rule"]
    if rule == "t0":
        return t >= t0 - 1e-9
    if rule == "t_start":
        return t >= t_start - 1e-9
    return abs(y) >= lc["insertion_lateral_offset"]
