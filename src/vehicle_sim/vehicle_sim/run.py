"""Stepping a scene one tick at a time (`SceneSimulator`), or to the end at full speed (`run_scene`).

The simulator node and every offline run use the same `SceneSimulator.advance`: AV_LC
drives on IDM in its own lane until its lane change starts; from then on its motion comes
from outside, either a prescribed callable t -> (x, y, v, a) of its front bumper (the
planner's quintic, offline) or the state the node's bicycle model produced. The
target-lane follower starts to follow AV_LC by the scenario's insertion rule.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from vehicle_sim.metrics.braking import BrakingEvent, BrakingMonitor
from vehicle_sim.noise import AccelerationNoise
from vehicle_sim.parameters import AV, EXTERNAL
from vehicle_sim.platoon import PlatoonState, collisions, start_history, step
from vehicle_sim.scenario import ROLE_AV, ROLE_HV, TARGET_LANE, Scene
from vehicle_sim.schedule import LaneChangeSchedule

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
    braking: list[BrakingEvent] = field(default_factory=list)


class SceneSimulator(LaneChangeSchedule):
    """One scene stepped tick by tick from its t0 (the time of `scene.state`)."""

    def __init__(self, scene: Scene, config: dict):
        self.scene = scene
        self.config = config
        self.dt = config["dt"]
        self.t0 = scene.state.t
        self.steps_done = 0
        self.state = scene.state.copy()
        self.params = scene.params.subset(slice(None))
        self.params.model = self.params.model.copy()
        self.params.model[scene.av_lc] = AV  # stage 1: AV_LC drives on IDM in its own lane
        self.leader = scene.leader.copy()
        self.history = start_history(self.state, self.params, self.leader, self.dt)
        self.y_av_lc = 0.0
        self.t_start: float | None = None  # set when a lane change is scheduled
        self.finished = False  # AV_LC arrived and follows on its own model (finish_lane_change)
        self.insertion_time: float | None = None
        self.collisions: list[CollisionEvent] = []
        self.braking = BrakingMonitor(
            scene.ids,
            np.isin(scene.roles, (ROLE_HV, ROLE_AV)),
            scene.params.hard_braking_decel,
            scene.params.emergency_decel,
        )
        self._seen: set[frozenset[int]] = set()
        self._external = np.zeros(self.state.x.shape[0])
        self.noise = AccelerationNoise.of(self.params, self.dt, config["seed"])
        self.prescribed: dict[int, tuple[float, Callable[[float], float]]] = {}  # index -> (from, t -> accel)
        self.joins: list[tuple] = []  # (time, index, behind, model, place) still to come
        # a planner on the car picks its gap as it goes: AV_LC enters the one it is beside at the insertion
        self.insert_beside = False

    def prescribe(self, index: int, accel: Callable[[float], float], start: float) -> None:
        """From `start` on, drive vehicle `index` by the acceleration accel(t) instead of its
        driver model (a fault scenario: e.g. hard braking); integrated as every vehicle, never reversing."""
        self.prescribed[index] = (start, accel)

    def schedule_join(self, index: int, t: float, behind: int | None, model: int, place=None) -> None:
        """At time t, vehicle `index` (on the ramp, not in the target lane) enters it behind
        vehicle `behind` (`join`); `place(state)`, if given, is its front bumper's x then."""
        self.joins.append((t, index, behind, model, place))

    def join(self, index: int, behind: int | None, model: int, place=None) -> None:
        """Vehicle `index` enters the target lane right behind vehicle `behind` (None: the nearest
        target-lane vehicle ahead of it), where it is now (or at `place(state)`): it follows
        `behind`, the vehicle that followed `behind` follows it, and it drives on `model` from
        now on. The scene (lanes, leaders before the insertion) says so from here."""
        if place is not None:
            self.state.x[index] = place(self.state)
        scene = self.scene
        if behind is None:
            lane = np.array(scene.target_lane)
            ahead = lane[self.state.x[lane] - scene.params.length[lane] > self.state.x[index]]
            behind = int(ahead[np.argmin(self.state.x[ahead])])
        leader = scene.leader.copy()
        leader[(leader == behind) & (scene.lanes == TARGET_LANE)] = index
        leader[index] = behind
        lanes = scene.lanes.copy()
        lanes[index] = TARGET_LANE
        self.scene = replace(scene, leader=leader, lanes=lanes)
        self.leader = self.scene.leaders_after_insertion() if self.insertion_time is not None else leader.copy()
        self.params.model[index] = model

    def cancel_lane_change(self) -> None:
        """Drop a scheduled lane change that has not started: AV_LC stays on IDM in its lane."""
        self._drop_schedule()
        self.insertion_time = None
        self.leader = self.scene.leader.copy()

    def end_lane_change(self) -> None:
        """AV_LC is back in its own lane (an aborted lane change): IDM behind its own leader again,
        the follower behind the vehicle ahead of the gap."""
        self.t_start = None
        self.insertion_time = None
        self.leader = self.scene.leader.copy()
        self.params.model[self.scene.av_lc] = AV
        self.y_av_lc = 0.0

    def finish_lane_change(self, lane_width: float) -> None:
        """AV_LC has arrived in the target lane: from now on it follows the vehicle ahead of the
        gap on its own car-following model (IDM), its motion no longer comes from outside."""
        if self.insertion_time is None:
            self.leader = self._insertion_leaders()
            self.insertion_time = self.t
        self.params.model[self.scene.av_lc] = AV
        self.y_av_lc = lane_width
        self.finished = True

    def advance(
        self, av_lc: tuple[float, float, float, float] | Callable[[float], tuple] | None = None
    ) -> PlatoonState:
        """Step once. For a step that begins at or after t_start, `av_lc` gives AV_LC's
        (x, y, v, a) at the end of the step: a tuple, or a callable of that time. The step
        that ends at t_start is still IDM's, so the plan starts from IDM's state there."""
        i = self.scene.av_lc
        t = self.t
        stage2 = self.in_stage2(t)
        if stage2 and self.params.model[i] != EXTERNAL:
            self.params.model[i] = EXTERNAL
        for join in [j for j in self.joins if t >= j[0] - 1e-9]:
            self.joins.remove(join)
            self.join(*join[1:])
        if self.insertion_time is None and self.t_start is not None and self._inserts(t):
            self.leader = self._insertion_leaders()
            self.insertion_time = t
        if self.noise is not None:  # the drivers' noise over this step (0 for AV_LC and the obstacles)
            self._external[:] = self.noise.value
        # a prescribed AV_LC's acceleration enters its follower's jerk: pass it on
        self._external[i] = self.state.a[i] if self.params.model[i] == EXTERNAL else 0.0
        for j, (start, accel) in self.prescribed.items():
            if t >= start - 1e-9:
                self.params.model[j] = EXTERNAL
                self._external[j] = accel(t)
        self.state, collided = step(self.state, self.params, self.leader, self.history, self.dt, self._external)
        if self.noise is not None:
            unclipped = (self.params.noise_sigma > 0) & (self.state.a == self.state.demand)
            self.state.jerk[unclipped] += self.noise.rate[unclipped]
            self.noise.advance()
        self.steps_done += 1
        self.state.t = self.t
        self.braking.update(self.state.t, self.state.a, self.state.demand)
        if stage2:  # the step began at or after t_start: AV_LC's motion came from outside
            if av_lc is None:
                raise ValueError(f"AV_LC's motion is needed at t = {self.state.t:.2f} s (stage 2)")
            x_i, self.y_av_lc, v_i, a_i = av_lc(self.state.t) if callable(av_lc) else av_lc
            self.state.x[i], self.state.v[i], self.state.a[i] = x_i, v_i, a_i
        if stage2:  # where AV_LC really is
            collided = collisions(self.state.x, self.params, self.leader)
        self._hold_at_contact(collided)
        for follower in np.flatnonzero(collided):
            pair = (int(self.scene.ids[follower]), int(self.scene.ids[self.leader[follower]]))
            if frozenset(pair) not in self._seen:  # once per pair, whichever is behind
                self._seen.add(frozenset(pair))
                self.collisions.append(CollisionEvent(self.state.t, *pair))
        return self.state

    def _insertion_leaders(self) -> np.ndarray:
        """Leaders once AV_LC is in the target lane: the scene's gap (the follower follows AV_LC),
        or with `insert_beside` the gap AV_LC is beside now (by front bumper: the nearest
        target-lane vehicle ahead leads it, the nearest behind follows it). The scene's gap only
        while AV_LC fits in it: a plan made later than the scene (a request asked again, a
        replan after a cancel) may take another gap, and a follower made to follow a car it is
        level with or ahead of would be put at its rear (`_hold_at_contact`), moved back in one
        step; AV_LC enters the gap it is beside then."""
        if not self.insert_beside and self._fits_scene_gap():
            return self.scene.leaders_after_insertion()
        i, x = self.scene.av_lc, self.state.x
        lane = np.array(self.scene.target_lane)
        ahead, behind = lane[x[lane] >= x[i]], lane[x[lane] < x[i]]
        leader = self.scene.leader.copy()
        leader[i] = int(ahead[np.argmin(x[ahead])]) if ahead.size else -1
        if behind.size:
            leader[int(behind[np.argmax(x[behind])])] = i
        return leader

    def _fits_scene_gap(self) -> bool:
        """AV_LC's body lies between the scene's gap leader's rear and its follower's front."""
        scene, x, length = self.scene, self.state.x, self.params.length
        i, follower = scene.av_lc, scene.follower
        leader = scene.leader[follower]
        behind = x[follower] <= x[i] - length[i]
        ahead = leader < 0 or x[leader] - length[leader] >= x[i]
        return bool(behind and ahead)

    def _hold_at_contact(self, collided: np.ndarray) -> None:
        """A driven vehicle that reached its leader stays at contact (its front at the leader's
        rear), at no more than the leader's speed: bodies do not pass through each other, and
        whoever follows meets the wreck where it is (a collision is still a collision: counted
        once per pair)."""
        s, p = self.state, self.params
        for j in np.flatnonzero(collided & (p.model != EXTERNAL)):
            lead = self.leader[j]
            s.x[j] = min(s.x[j], s.x[lead] - p.length[lead])
            if s.v[j] > s.v[lead]:
                s.v[j], s.a[j] = s.v[lead], s.a[lead]

    def _inserts(self, t: float) -> bool:
        lc = self.config["lane_change"]
        rule = lc["insertion_rule"]
        if rule == "t0":
            return t >= self.t0 - 1e-9
        if rule == "t_start":
            return t >= self.t_start - 1e-9
        return abs(self.y_av_lc) >= lc["insertion_lateral_offset"]


def run_scene(
    scene: Scene,
    config: dict,
    t_end: float,
    motion: Motion | None = None,
    t_start: float | None = None,
    record_every: int = 1,
) -> Trajectories:
    """Simulate scene from t0 to t_end; AV_LC follows `motion` from `t_start` if given."""
    sim = SceneSimulator(scene, config)
    if motion is not None and t_start is not None:
        sim.schedule_lane_change(t_start)
    steps = round((t_end - sim.t0) / sim.dt)
    rows = steps // record_every + 1
    n = sim.state.x.shape[0]
    out = Trajectories(np.empty(rows), *(np.empty((rows, n)) for _ in range(4)), np.zeros(rows), None)

    def record(row: int) -> None:
        s = sim.state
        out.t[row] = s.t
        out.x[row], out.v[row], out.a[row], out.jerk[row] = s.x, s.v, s.a, s.jerk
        out.y_av_lc[row] = sim.y_av_lc

    record(0)
    for k in range(steps):
        sim.advance(motion)
        if (k + 1) % record_every == 0:
            record((k + 1) // record_every)
    out.insertion_time = sim.insertion_time
    out.collisions = sim.collisions
    out.braking = sim.braking.events
    return out
