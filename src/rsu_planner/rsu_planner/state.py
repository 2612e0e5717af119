"""What the planner knows at t0, and the predictions that do not depend on the candidate.

Built from a vehicle_sim Scene (the simulator's state at the decision time). Two things
are the same for every candidate and are simulated once, with the simulator's own code:
AV_LC's stage 1 (IDM in its own lane behind the stopped vehicles, paper §II) and the
target-lane vehicle ahead of the gap (unaffected by anything behind it). The followers'
reaction histories are taken as steady before t0 (the target lane is warmed up).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from vehicle_sim.engines import engine_drivers, followers_see
from vehicle_sim.parameters import AV, EXTERNAL, DriverParams
from vehicle_sim.platoon import (
    Leaders,
    PlatoonState,
    PrescribedLeaderRuns,
    advance,
    run_with_prescribed_leader,
    start_history,
)
from vehicle_sim.road import ORIGIN_LANE, ROLE_AV, ROLE_HV, TARGET_LANE
from vehicle_sim.run import run_scene
from vehicle_sim.scenario import Scene, as_observed

from rsu_planner.commitments import Commitment, CommittedTrack, on_grid
from rsu_planner.settings import prediction_drivers


@dataclass
class Track:
    """A predicted motion sampled at t0 + k dt, k = 0..K: front-bumper x, speed, acceleration, jerk."""

    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    jerk: np.ndarray


@dataclass
class PlanningState:
    t0: float
    dt: float
    steps: int  # K: prediction to t0 + K dt
    lane_width: float  # D0 (m): origin lane centre y = 0, target lane centre y = D0
    insertion_rule: str  # from when the followers follow AV_LC (the engine's: engines.followers_see)
    insertion_offset: float  # |y| from which they do, with lateral_overlap (m)
    own_leader_rule: str  # from when AV_LC's own cost counts the gap's leader as its leader (the scenario's)
    own_leader_offset: float  # (m)
    # AV_LC
    av_lc_id: int
    av_lc_length: float
    av_lc_width: float
    av_lc_desired_speed: float  # v0 of its efficiency cost (m/s)
    stage1: Track  # IDM behind the first obstacle, from t0
    stage1_leader_x: np.ndarray  # front bumper of AV_LC's stage-1 leader, (K+1,); inf without one
    stage1_leader_v: np.ndarray
    stage1_leader_length: float
    # target lane: the vehicle ahead of the gap and the m followers
    leader_id: int
    leader: Track
    leader_length: float
    leader_width: float
    follower_ids: np.ndarray  # (m,)
    followers: PlatoonState  # columns [virtual leader of follower 1, followers 1..m] at t0
    follower_params: DriverParams  # same columns; column 0 EXTERNAL
    follower_weights: np.ndarray  # omega_i (eq. 21-22), (m,)
    follower_decel_undisturbed: np.ndarray  # (m,) hardest predicted braking without the lane change (m/s^2)
    # obstacles in AV_LC's lane
    obstacle_ids: np.ndarray
    obstacle_x: np.ndarray  # front bumpers (m,) (standing)
    obstacle_length: np.ndarray
    obstacle_width: np.ndarray
    # [target-lane leader (EXTERNAL), AV_LC (its own car-following model, as the RSU knows it)]
    av_lc_params: DriverParams | None = None
    # AV_LC's lateral state at t0 (y, y', y'') and where its lateral quintic ends: (0, 0, 0) and
    # lane_width for a lane change planned before it starts; else a replan from mid-manoeuvre
    lateral: np.ndarray = field(default_factory=lambda: np.zeros(3))
    target_y: float | None = None  # None: the target lane centre (lane_width); 0.0: back (an abort)
    # other vehicles' active plans on this grid and frame (rsu_planner.commitments)
    committed: tuple[CommittedTrack, ...] = ()
    origin_lane: int = ORIGIN_LANE  # the lanes it changes between (vehicle_sim.road numbers)
    target_lane: int = TARGET_LANE
    # the followers' prediction set-up per row count (`follower_runs`); a `replace` starts empty
    _follower_runs: dict[int, PrescribedLeaderRuns] = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def end_y(self) -> float:
        return self.lane_width if self.target_y is None else self.target_y

    @property
    def times(self) -> np.ndarray:
        return self.t0 + self.dt * np.arange(self.steps + 1)

    @cached_property
    def committed_stacked(self) -> tuple[np.ndarray, ...]:
        """The commitments' x, y, heading (C, 1, K+1) and length, width (C, 1, 1), stacked once
        per state: every batch's clearance takes them side by side."""
        tracks = self.committed
        paths = [np.stack([getattr(t, name) for t in tracks])[:, None] for name in ("x", "y", "heading")]
        sizes = [np.array([getattr(t, name) for t in tracks], float)[:, None, None] for name in ("length", "width")]
        return (*paths, *sizes)

    def follower_runs(self, rows: int) -> PrescribedLeaderRuns:
        """The followers' prediction for `rows` candidates, set up once per state and row count
        (their steady history and gathers): every batch from this state shares their past."""
        if rows not in self._follower_runs:
            n = self.followers.x.shape[-1]
            leader = np.arange(-1, n - 1)  # each follows the one ahead, the first the virtual leader
            self._follower_runs[rows] = PrescribedLeaderRuns(
                self.followers, self.follower_params, leader, self.dt, (rows, n)
            )
        return self._follower_runs[rows]


def follower_weights(v_followers: np.ndarray, x_followers: np.ndarray, v_lc: float, x_lc: float) -> np.ndarray:
    """omega_i = sigma_i / sum(sigma), sigma_i = |v_i - v_LC| / sqrt(x_LC - x_i) (eq. 21-22).

    When every follower has AV_LC's speed (all sigma = 0, eq. 22 undefined) the weights are
    equal, 1/m: no follower is singled out by the relative speed.
    """
    distance = np.maximum(np.abs(x_lc - np.asarray(x_followers, float)), 1e-6)
    sigma = np.abs(np.asarray(v_followers, float) - v_lc) / np.sqrt(distance)
    total = sigma.sum()
    if total <= 1e-12:
        return np.full(sigma.shape, 1.0 / sigma.size)
    return sigma / total


def predict_scene(scene: Scene, config: dict, steps: int) -> Track:
    """Every vehicle's x, v, a, jerk (K+1, n) with no lane change, as `run_scene` simulates it,
    in one compiled call: column 0 (the frontmost target-lane vehicle, driven from outside)
    holds its speed, AV_LC drives on IDM behind its leader, the stopped vehicles stand.
    Falls back to `run_scene` for a scene whose column 0 is driven by a model or that has noise."""
    params = scene.params.subset(slice(None))
    params.model = params.model.copy()
    params.model[scene.av_lc] = AV
    s, dt = scene.state, config["dt"]
    if params.model[0] != EXTERNAL or np.any(params.noise_sigma > 0):
        run = run_scene(scene, config, t_end=s.t + steps * dt)
        return Track(run.x, run.v, run.a, run.jerk)
    start = PlatoonState(s.t, *(q[None, :].copy() for q in (s.x, s.v, s.a, s.jerk)))
    k = np.arange(steps + 1)
    lead_x, lead_v = (s.x[0] + s.v[0] * dt * k)[None, :], np.full((1, steps + 1), s.v[0])
    x, v, a, jerk = run_with_prescribed_leader(start, params, scene.leader, dt, lead_x, lead_v, np.zeros_like(lead_x))
    # row k as run_scene records it: the state after step k, with the a and jerk applied over it
    a, jerk = (np.concatenate([q0[None, :], q[0]], axis=0) for q0, q in ((s.a, a), (s.jerk, jerk)))
    return Track(x[0], v[0], a, jerk)


def _reacting_to_insertions(scene: Scene, config: dict, run: Track, tracks: list[CommittedTrack]) -> Track:
    """`run` with the target lane reacting to committed vehicles that enter it ahead of the gap:
    from its insertion step each one is followed by the target-lane vehicle that was behind it
    (and it by the one ahead), driven along its committed track (as vehicle_sim.run joins a
    vehicle; a plain loop of `vehicle_sim.platoon.advance`, the engine the prediction runs on)."""
    n, dt, s = scene.state.x.shape[0], config["dt"], scene.state
    m, steps = len(tracks), run.x.shape[0] - 1
    params = scene.params.appended(scene.params.subset(np.full(m, scene.av_lc)))
    params.model = params.model.copy()
    params.model[scene.av_lc] = AV  # no lane change: AV_LC on IDM behind its leader, as predict_scene
    params.model[n:] = EXTERNAL
    params.length[n:] = [c.length for c in tracks]
    params.width[n:] = [c.width for c in tracks]
    start = [[getattr(c, name)[0] for c in tracks] for name in ("x", "v", "a")] + [[0.0] * m]
    initial = (s.x, s.v, s.a, s.jerk)
    state = PlatoonState(s.t, *(np.concatenate([q, first]) for q, first in zip(initial, start, strict=True)))
    leader = np.concatenate([scene.leader, np.full(m, -1)])
    target = np.flatnonzero(scene.lanes == scene.lanes[scene.follower])
    switches = {}  # step -> [(committed column, the target-lane vehicle ahead of it or -1)]
    for k, c in enumerate(tracks):
        ahead = target[run.x[c.k_insert, target] > c.x[c.k_insert]]
        front = int(ahead[np.argmin(run.x[c.k_insert, ahead])]) if ahead.size else -1
        switches.setdefault(c.k_insert, []).append((n + k, front))
    history = start_history(state, params, leader, dt)
    external = np.zeros(n + m)
    in_lane = np.isin(np.arange(n + m), target)
    out = [np.empty((steps + 1, n)) for _ in range(4)]
    for q, first in zip(out, initial, strict=True):
        q[0] = first
    leaders = Leaders(leader, params, state.x.shape)  # rebuilt only when the topology changes
    for k in range(steps):
        for column, front in switches.get(k, ()):
            leader[(leader == front) & in_lane] = column
            leader[column], in_lane[column] = front, True
            leaders = Leaders(leader, params, state.x.shape)
        external[n:] = [c.a[k] for c in tracks]
        state = advance(state, params, leaders, history, dt, external)  # (no collision check: a prediction)
        state.x[n:], state.v[n:] = [c.x[k + 1] for c in tracks], [c.v[k + 1] for c in tracks]
        for q, now in zip(out, (state.x, state.v, state.a, state.jerk), strict=True):
            q[k + 1] = now[:n]
    return Track(*out)


def _lane_keepers(scene: Scene, run: Track, steps: int) -> tuple[CommittedTrack, ...]:
    """The traffic ahead of AV_LC in its own lane as the scene's prediction drives it (it keeps
    its lane): tracks for AV_LC's collision check (its stage 1 already follows them)."""
    i = scene.av_lc
    keepers = np.flatnonzero(np.isin(scene.roles, (ROLE_HV, ROLE_AV)) & (scene.lanes == scene.lanes[i]))
    zeros = np.zeros(steps + 1)
    return tuple(
        CommittedTrack(int(scene.ids[j]), run.x[:, j].copy(), zeros, zeros, run.v[:, j].copy(), run.a[:, j].copy(),
                       float(scene.params.length[j]), float(scene.params.width[j]), steps + 1, False, True)
        for j in keepers
    )  # fmt: skip


def _stage1_behind_commitments(scene: Scene, run: Track, committed, lane_width: float, dt: float):
    """AV_LC's stage 1 when committed vehicles drive ahead of it in its lane: IDM behind the
    nearest of them while it is still in the lane (|y| < D0 / 2), else behind the first stopped
    vehicle. Returns (stage1 Track, leader front x, leader v, leader length) or None when no
    commitment is ahead of it in its lane at t0 (then the scene's prediction stands)."""
    i = scene.av_lc
    x0 = scene.state.x[i]
    ahead = [c for c in committed if not c.lane_keeper and abs(c.y[0]) < 0.5 * lane_width and c.x[0] > x0]
    if not ahead:
        return None
    obstacle = scene.leader[i]
    # candidate leaders' rear bumpers (C, K+1), inf where one is not ahead in the lane
    rears, speeds, accels = [], [], []
    if obstacle >= 0:
        rears.append(run.x[:, obstacle] - scene.params.length[obstacle])
        speeds.append(run.v[:, obstacle])
        accels.append(run.a[:, obstacle])
    for c in ahead:
        rears.append(np.where(np.abs(c.y) < 0.5 * lane_width, c.x - c.length, np.inf))
        speeds.append(c.v)
        accels.append(c.a)
    rears, speeds, accels = np.stack(rears), np.stack(speeds), np.stack(accels)
    pick = rears.argmin(axis=0)[None, :]
    rear, v, a = (np.take_along_axis(q, pick, axis=0)[0] for q in (rears, speeds, accels))
    free = ~np.isfinite(rear)  # nobody ahead: a leader far away at AV_LC's speed stands in
    length = float(ahead[0].length)
    lead_x = np.where(free, x0 + 1e4, rear + length)
    v, a = np.where(free, scene.state.v[i], v), np.where(free, 0.0, a)
    params = scene.params.subset([i, i])
    params.model = np.array([EXTERNAL, AV], dtype=params.model.dtype)
    params.length = np.array([length, scene.params.length[i]])
    s = scene.state
    start = PlatoonState(s.t, *(np.array([[lead0, q[i]]]) for lead0, q in
                                ((lead_x[0], s.x), (v[0], s.v), (a[0], s.a), (0.0, s.jerk))))  # fmt: skip
    x, vv, aa, jerk = run_with_prescribed_leader(
        start, params, np.array([-1, 0]), dt, lead_x[None, :], v[None, :], a[None, :]
    )
    own_a = np.concatenate([[s.a[i]], aa[0, :, 1]])
    own_j = np.concatenate([[s.jerk[i]], jerk[0, :, 1]])
    return Track(x[0, :, 1], vv[0, :, 1], own_a, own_j), lead_x, v, length


def planning_state(
    scene: Scene, config: dict, settings: dict, commitments: tuple[Commitment, ...] = ()
) -> PlanningState:
    """The planner's view of `scene` at its t0, with the candidate-independent predictions.

    Whatever drivers the scene holds, the planner predicts with its own nominal model
    (`settings["prediction"]`): it knows the observed state and sizes, not the drivers.
    `commitments`: other vehicles' active plans, part of the world it plans in. Its models are
    the ones the scenario's engine drives (`vehicle_sim.engines`: on SUMO, SUMO's
    IDM for the AVs and SUMO's moment of seeing a lane changer)."""
    scene = as_observed(scene, engine_drivers(config, prediction_drivers(settings)))
    dt = config["dt"]
    decisions = settings["decisions"]
    horizon = decisions["wait"][1] + decisions["duration"][1] + settings["settle_time"]
    steps = round(horizon / dt)
    t0 = scene.state.t
    lc = config["lane_change"]
    seen_rule, seen_offset = followers_see(config)
    i, f = scene.av_lc, scene.follower
    m = min(settings["followers"], int(np.sum(scene.lanes == scene.lanes[f])) - f)
    followers = np.arange(f, f + m)
    # one run without a lane change: AV_LC on IDM behind the obstacles, the target lane undisturbed
    run = predict_scene(scene, config, steps)
    leader_col = f - 1
    columns = np.concatenate([[leader_col], followers])
    state = scene.state
    fstate = PlatoonState(t0, *(getattr(state, k)[columns].copy() for k in ("x", "v", "a", "jerk")))
    params = scene.params.subset(columns)
    params.model = params.model.copy()
    params.model[0] = EXTERNAL  # the virtual leader is prescribed
    own = scene.params.subset([leader_col, i])
    own.model = np.array([EXTERNAL, AV], dtype=own.model.dtype)
    obstacles = scene.obstacles
    first_obstacle = scene.leader[i]
    has_stage1_leader = first_obstacle >= 0
    lanes = (int(scene.lanes[i]), int(scene.lanes[f]))
    times = t0 + dt * np.arange(steps + 1)
    committed = tuple(
        on_grid(c, times, lanes, lc["lane_width"], run.x[:, leader_col], run.x[:, f]) for c in commitments
    )
    ahead_of_gap = [
        track for c, track in zip(commitments, committed, strict=True)
        if c.target_lane == lanes[1] and track.k_insert <= steps
        and track.x[track.k_insert] > run.x[track.k_insert, leader_col]
    ]  # fmt: skip
    if ahead_of_gap:  # the gap's leader (and the lane behind it) reacts to them: predicted again
        run = _reacting_to_insertions(scene, config, run, ahead_of_gap)
        committed = tuple(
            on_grid(c, times, lanes, lc["lane_width"], run.x[:, leader_col], run.x[:, f]) for c in commitments
        )
    committed += _lane_keepers(scene, run, steps)
    stage1 = Track(run.x[:, i].copy(), run.v[:, i].copy(), run.a[:, i].copy(), run.jerk[:, i].copy())
    if has_stage1_leader:
        s1_leader = (
            run.x[:, first_obstacle].copy(),
            run.v[:, first_obstacle].copy(),
            float(scene.params.length[first_obstacle]),
        )
    else:
        s1_leader = (np.full(steps + 1, np.inf), np.zeros(steps + 1), 0.0)
    behind = (
        None
        if lc["stage1_leader"] != "obstacle"
        else _stage1_behind_commitments(scene, run, committed, lc["lane_width"], dt)
    )
    if behind is not None:
        stage1, s1_leader = behind[0], behind[1:]
    return PlanningState(
        t0=t0,
        dt=dt,
        steps=steps,
        lane_width=lc["lane_width"],
        insertion_rule=seen_rule,
        insertion_offset=seen_offset,
        own_leader_rule=lc["insertion_rule"],
        own_leader_offset=lc["insertion_lateral_offset"],
        av_lc_id=int(scene.ids[i]),
        av_lc_length=float(scene.params.length[i]),
        av_lc_width=float(scene.params.width[i]),
        av_lc_desired_speed=float(scene.params.desired_speed[i]),
        stage1=stage1,
        stage1_leader_x=s1_leader[0],
        stage1_leader_v=s1_leader[1],
        stage1_leader_length=s1_leader[2],
        leader_id=int(scene.ids[leader_col]),
        leader=Track(*(getattr(run, k)[:, leader_col].copy() for k in ("x", "v", "a", "jerk"))),
        leader_length=float(scene.params.length[leader_col]),
        leader_width=float(scene.params.width[leader_col]),
        follower_ids=scene.ids[followers].copy(),
        followers=fstate,
        follower_params=params,
        follower_weights=follower_weights(state.v[followers], state.x[followers], state.v[i], state.x[i]),
        follower_decel_undisturbed=-run.a[:, followers].min(axis=0),
        obstacle_ids=scene.ids[obstacles].copy(),
        obstacle_x=state.x[obstacles].copy(),
        obstacle_length=scene.params.length[obstacles].copy(),
        obstacle_width=scene.params.width[obstacles].copy(),
        av_lc_params=own,
        origin_lane=lanes[0],
        target_lane=lanes[1],
        committed=committed,
    )
