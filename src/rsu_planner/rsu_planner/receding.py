"""The receding-horizon RSU: replan from the observed state, switch with hysteresis, cancel, abort.

`RecedingPlanner` makes the decisions of a manoeuvre that the plan-once RSU (paper §II-§IV)
makes once at t0, again at every replan, without ROS. Its phases:

- PREPARE (before t_start): replan the remaining wait (at least the replan latency ahead),
  duration, v_end and distance offset from AV_LC's observed state;
- EXECUTE (t_start .. t_end): replan the remaining duration, v_end and offset; both quintics
  start from the current longitudinal and lateral state (wait fixed at 0);
- CANCELLED: the lane change was dropped before it began (AV_LC keeps its lane on IDM); the
  RSU keeps looking for a new execution point;
- ABORTING: a lateral quintic back to the origin lane centre while AV_LC drives on IDM behind
  its own leader; when it ends, CANCELLED;
- DONE: past t_end of the active plan.

Each replan re-evaluates the active plan from the new state (how it continues from there)
and runs NSGA-II warm-started from the last population moved to the new time, plus fresh
random members, for a fixed number of generations. A new plan replaces the active one when
it is feasible, passes the RSS check and costs `switch_margin` less; or when the active plan
became infeasible (at once) or failed the RSS check `unsafe_hysteresis` times in a row (held
to its own predicted RSS margin less `prediction_tolerance`, or to the rule itself:
`safety_check.active_against`).
With no acceptable new plan: CANCEL in PREPARE; in EXECUTE, ABORT when AV_LC is still within
`abort_max_offset` of its lane and the return path is feasible and safe, else BRAKE: finish
the lateral motion while following the target-lane vehicle ahead on IDM (AV_LC's own
controller, bounded at its emergency deceleration), the safest motion left.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from vehicle_sim.platoon import PlatoonState, run_with_prescribed_leader
from vehicle_sim.scenario import Scene

from rsu_planner.commitments import Commitment, commitment_from_evaluation
from rsu_planner.evaluation import CONSTRAINTS, Evaluation, evaluate, evaluate_motion
from rsu_planner.planner import STATUS_OK, PlanResult, plan
from rsu_planner.problem import RESOLUTION
from rsu_planner.quintic import derivative_table, quintic_coefficients
from rsu_planner.safety_check import GapCheck, RssParams, check_gaps, gap_margins
from rsu_planner.state import PlanningState, Track, planning_state
from rsu_planner.trajectory import Motion, lane_change_start, natural_distance

PREPARE, EXECUTE, CANCELLED, ABORTING, DONE = "PREPARE", "EXECUTE", "CANCELLED", "ABORTING", "DONE"
KEEP, PLAN, SWITCH, CANCEL, ABORT, BRAKE, FINISH, NONE = (
    "keep", "plan", "switch", "cancel", "abort", "brake", "finish", "none"
)  # fmt: skip
QUINTIC, RETURN, FOLLOW = "quintic", "return", "follow"  # how an ActivePlan moves AV_LC


@dataclass
class ActivePlan:
    """The plan the tracker follows: quintics in tau = t - t_start (an abort: sampled motion)."""

    revision: int
    t_plan: float  # time of the state it was planned from (s)
    t_start: float
    t_end: float
    decisions: np.ndarray  # [wait, duration, v_end, distance_offset] from t_plan
    x_coeffs: np.ndarray
    y_coeffs: np.ndarray
    j_lc: float
    j_tf: float
    # QUINTIC: a lane change; RETURN (an abort) and FOLLOW (braking): the lateral quintic with the
    # longitudinal one between AV_LC's IDM states now and at t_end (what a plan message carries)
    kind: str = QUINTIC
    # its own predicted RSS margin (`cancel` set, m) at t_plan + k dt, as it was planned: the
    # monitor holds the observed world to it, not to the rule (`safety_check.prediction_tolerance`)
    rss_margins: np.ndarray | None = None
    commitment: Commitment | None = None  # its motion as other vehicles' plans see it

    @property
    def aborting(self) -> bool:
        return self.kind == RETURN

    @property
    def total(self) -> float:
        return self.j_lc + self.j_tf

    def end_state(self) -> tuple[float, float]:
        """x at t_end and v_end."""
        duration = self.t_end - self.t_start
        return float(np.polyval(self.x_coeffs[::-1], duration)), float(self.decisions[2])


@dataclass
class Decision:
    t: float  # time of the state it was made from (s)
    action: str  # KEEP, PLAN, SWITCH, CANCEL, ABORT, FINISH, NONE
    phase: str  # the phase after it
    plan: ActivePlan | None  # the active plan after it
    reason: str = ""
    wall_time: float = 0.0  # s the replan took
    result: PlanResult | None = None
    planned_from: tuple | None = None  # (PlanningState, settings) of the replan (a benchmark's cold comparison)


def offset_from_now(state: PlanningState, x_end, v_end, remaining):
    """The distance offset (decision 4) of a lane change that ends at x_end with v_end in
    `remaining` s, from AV_LC's state now (a started plan or member, re-anchored)."""
    s1 = state.stage1
    return (x_end - s1.x[0]) - natural_distance(s1.v[0], s1.a[0], v_end, remaining)


@dataclass
class RecedingPlanner:
    """One manoeuvre's decisions over time. `config` is the scenario's, `settings` the planner's
    (with its `replan` and `safety_check` sections)."""

    config: dict
    settings: dict
    phase: str = PREPARE
    active: ActivePlan | None = None
    revision: int = 0
    unsafe_count: int = 0
    switches: int = 0
    population: np.ndarray | None = None  # the last replan's decisions (the next one's warm start)
    population_state: PlanningState | None = None  # the state the last population was planned from
    log: list[Decision] = field(default_factory=list)
    last_planned_from: tuple | None = None
    on_wall_time: bool = False  # a deployment's clock, not a lockstep simulation's: replan.max_wall_ms applies
    commitments: tuple[Commitment, ...] = ()  # other vehicles' active plans, set before each start/update

    @property
    def replan(self) -> dict:
        return self.settings["replan"]

    def rss(self, phase: str) -> RssParams:
        return RssParams.of(self.settings["safety_check"][phase])

    # ------------------------------------------------------------------ entry points

    def start(self, scene: Scene, result: PlanResult | None = None) -> Decision:
        """The first (cold) plan at the scene's t0, as the plan-once RSU makes it (or `result`,
        that plan made already from the same scene and settings)."""
        started = time.perf_counter()
        state = planning_state(scene, self.config, self.settings, self.commitments)
        result = plan(state, self.settings) if result is None else result
        self._keep_population(result, state)
        self.last_planned_from = (state, self.settings)
        if result.status != STATUS_OK:
            self.phase = CANCELLED
            return self._record(Decision(state.t0, NONE, self.phase, None, result.reason, _since(started), result))
        self.active = self._active_from(result.selected.decisions, state, result.selected.j_lc, result.selected.j_tf)
        return self._record(Decision(state.t0, PLAN, self.phase, self.active, "", _since(started), result))

    def update(self, scene: Scene, lateral=(0.0, 0.0, 0.0)) -> Decision:
        """A replan from the observed `scene` at its time, AV_LC's lateral state (y, y', y'')."""
        t = scene.state.t
        started = time.perf_counter()
        self._advance_phase(t)
        if self.phase == DONE:
            return self._record(Decision(t, FINISH if self.log[-1].phase != DONE else NONE, DONE, self.active))
        if self.phase == ABORTING:
            return self._record(Decision(t, KEEP, self.phase, self.active, "returning to the origin lane"))
        if self.phase == PREPARE and self.active.t_start <= t + self.replan["latency"] + 1e-9:
            return self._record(Decision(t, KEEP, self.phase, self.active, "execution point within the latency"))
        executing = self.phase == EXECUTE
        settings = self.phase_settings(executing, float(np.abs(lateral[0])))
        state = planning_state(scene, self.config, settings, self.commitments)
        if executing:
            state = replace(state, lateral=np.asarray(lateral, float))
        active_ok, active_reason, active_eval = True, "", None
        if self.active is not None and self.active.kind == FOLLOW:
            active_ok, active_reason = False, "braking behind the target-lane leader"
        elif self.active is not None:
            own = self.active_state(state)
            active_eval = evaluate(own, self.continued_decisions(own)[None, :], settings)
            feasible = bool(np.all(active_eval.constraints[0] <= 0))
            by_plan = self.settings["safety_check"]["active_against"] == "plan"
            floor = self.planned_floor(t, state) if by_plan else 0.0
            gaps = self.gap_check(state, active_eval, self.rss("cancel"), floor)
            self.unsafe_count = 0 if gaps.safe else self.unsafe_count + 1
            if not feasible:
                broken = [CONSTRAINTS[j][0] for j in np.flatnonzero(active_eval.constraints[0] > 0)]
                active_ok, active_reason = False, f"active plan infeasible from the observed state: {', '.join(broken)}"
            elif self.unsafe_count >= self.replan["unsafe_hysteresis"]:
                active_ok, active_reason = False, f"active plan unsafe {self.unsafe_count}x: {gaps.reason}"
        result = plan(
            state,
            settings,
            initial=self.warm_start(state, executing, settings),
            generations=self.replan["generations"],
            max_wall_ms=self.replan["max_wall_ms"] if self.on_wall_time else 0.0,
        )
        self._keep_population(result, state)
        self.last_planned_from = (state, settings)
        new_ok, new_reason, new_eval = self._acceptable(result, state, settings, EXECUTE if executing else PREPARE)
        wall = _since(started)
        if new_ok:
            new = result.selected
            if self.active is None:
                return self._take(result, state, PLAN, "a new execution point", wall, new_eval)
            # crossing, a new plan may not put the arrival off unless the active one is unsafe: cost falls
            # with a longer manoeuvre, and switches that each end later never arrive; braking behind the
            # target-lane leader (FOLLOW) is the safest motion left and ends its lateral motion as it is
            later = executing and state.t0 + float(new.decisions[0] + new.decisions[1]) > self.active.t_end + 1e-9
            if self.active.kind == FOLLOW and later:
                return self._record(Decision(t, KEEP, self.phase, self.active, f"{active_reason} to the end", wall))
            if not active_ok:  # (an active FOLLOW plan is never ok: braking, it has no quintic to judge)
                return self._take(result, state, SWITCH, active_reason, wall, new_eval)
            active_total = float(active_eval.objectives[0].sum())
            if new.total < active_total * (1.0 - self.replan["switch_margin"]) and not later:
                return self._take(result, state, SWITCH, f"cost {new.total:.3f} < {active_total:.3f}", wall, new_eval)
            return self._record(Decision(t, KEEP, self.phase, self.active, "", wall, result))
        if active_ok and self.active is not None:
            return self._record(Decision(t, KEEP, self.phase, self.active, new_reason, wall, result))
        if self.phase in (PREPARE, CANCELLED):
            self.phase, self.active, self.unsafe_count = CANCELLED, None, 0
            return self._record(Decision(t, CANCEL if self.log[-1].phase != CANCELLED else NONE, self.phase, None,
                                         f"{active_reason or 'no plan'}; {new_reason}", wall, result))  # fmt: skip
        why = f"{active_reason}; {new_reason}"
        abort = self.abort_plan(scene, lateral)
        if abort is not None:
            self.phase, self.active, self.unsafe_count = ABORTING, abort, 0
            return self._record(Decision(t, ABORT, self.phase, abort, why, _since(started), result))
        if self.active.kind == FOLLOW:
            return self._record(Decision(t, KEEP, self.phase, self.active, why, _since(started), result))
        self.active, self.unsafe_count = self.brake_plan(state), 0
        return self._record(
            Decision(t, BRAKE, self.phase, self.active, f"{why}; no safe return", _since(started), result)
        )

    # ------------------------------------------------------------------ parts

    def phase_settings(self, executing: bool, offset: float) -> dict:
        """The planner settings of a replan: what is left to decide."""
        decisions = dict(self.settings["decisions"])
        constraints = dict(self.settings["constraints"])
        if executing:
            decisions["wait"] = [0.0, 0.0]
            decisions["duration"] = [self.replan["min_duration"], decisions["duration"][1]]
            # the lane change's distance bound shrinks with the lateral distance left
            left = max(0.0, 1.0 - offset / self.config["lane_change"]["lane_width"])
            constraints["distance_min"] = constraints["distance_min"] * left
        else:
            low = np.ceil(self.replan["latency"] / RESOLUTION - 1e-9) * RESOLUTION
            decisions["wait"] = [max(low, decisions["wait"][0]), max(low, decisions["wait"][1])]
        return {**self.settings, "decisions": decisions, "constraints": constraints}

    def active_state(self, state: PlanningState) -> PlanningState:
        """`state` with AV_LC where the active plan has it now, once the lane change runs: the rest
        of a quintic is the quintic between its state now and its end, so the active plan is
        judged as the tracker follows it (not refitted to the tracking error)."""
        a = self.active
        tau = state.t0 - a.t_start
        if tau < -1e-9 or a.kind != QUINTIC:
            return state
        tau = min(tau, a.t_end - a.t_start)
        table = derivative_table(np.stack([a.x_coeffs, a.y_coeffs])[None], np.array([[tau]]), 3)[0, :, :, 0]
        s1 = state.stage1
        now = (*table[0], s1.jerk[0])  # x, x', x'' of the plan now; the jerk as observed
        tracks = (s1.x, s1.v, s1.a, s1.jerk)
        stage1 = Track(*(np.concatenate([[value], q[1:]]) for value, q in zip(now, tracks, strict=True)))
        return replace(state, stage1=stage1, lateral=table[1].copy())

    def continued_decisions(self, state: PlanningState) -> np.ndarray:
        """The active plan as decisions from `state`: its t_start, t_end and end speed kept; in
        EXECUTE, the distance offset that ends where it ends, from AV_LC's current state."""
        a = self.active
        t = state.t0
        if t < a.t_start - 1e-9:
            return np.array([a.t_start - t, a.t_end - a.t_start, a.decisions[2], a.decisions[3]])
        remaining = max(a.t_end - t, state.dt)
        x_end, v_end = a.end_state()
        return np.array([0.0, remaining, v_end, offset_from_now(state, x_end, v_end, remaining)])

    def warm_start(self, state: PlanningState, executing: bool, settings: dict) -> np.ndarray:
        """The last population moved to the time of `state`, its last `fresh_share` replaced by
        seeded random members (the same for the same revision and time: deterministic). A member
        whose lane change has started keeps its end (time, position, speed): its remaining
        duration and its distance offset are taken again from AV_LC's state now."""
        pop = self.population.copy()
        t = state.t0
        shift = t - self.population_state.t0
        bounds = np.array([settings["decisions"][k] for k in ("wait", "duration", "v_end", "distance_offset")])
        if executing:
            started = pop[:, 0] <= shift + 1e-9  # members whose own t_start has passed
            _, x_start, _, _, distance = lane_change_start(self.population_state, pop)
            remaining = pop[:, 0] + pop[:, 1] - shift
            end = x_start + distance
            offset = offset_from_now(state, end, pop[:, 2], np.maximum(remaining, state.dt))
            pop[:, 1] = np.where(started, remaining, pop[:, 1])
            pop[:, 3] = np.where(started, offset, pop[:, 3])
            pop[:, 0] = 0.0
        else:
            pop[:, 0] = pop[:, 0] - shift
        size = self.settings["solver"]["population"]
        pop = np.resize(pop, (size, 4))  # a smaller last population is repeated to the size
        fresh = round(self.replan["fresh_share"] * size)
        rng = np.random.default_rng([self.settings["solver"]["seed"], self.revision, round(t / RESOLUTION)])
        if fresh:
            pop[-fresh:] = rng.uniform(bounds[:, 0], bounds[:, 1], size=(fresh, 4))
        return np.clip(np.round(pop / RESOLUTION) * RESOLUTION, bounds[:, 0], bounds[:, 1])

    def gap_check(self, state: PlanningState, ev: Evaluation, params: RssParams, floor=0.0) -> GapCheck:
        """RSS check of the first candidate of `ev` over the next `lookahead` seconds of its
        prediction (sample 0 is the observed state), against `floor` (`check_gaps`)."""
        k = self.lookahead_samples(state)
        m = ev.motion
        neighbours = _neighbours(state, ev, k)
        floor = floor[:k] if np.ndim(floor) else floor
        return check_gaps(
            m.y[0, :k], m.x[0, :k], m.vx[0, :k], state.av_lc_length, neighbours, state.lane_width, params, floor
        )

    def lookahead_samples(self, state: PlanningState) -> int:
        return min(round(self.settings["safety_check"]["lookahead"] / state.dt), state.steps) + 1

    def own_margins(self, state: PlanningState, ev: Evaluation) -> np.ndarray:
        """The `cancel` set's RSS margin (m) of the first candidate of `ev` at every step of its prediction."""
        m = ev.motion
        neighbours = _neighbours(state, ev, m.x.shape[1])
        _, margins, _, _ = gap_margins(
            m.y[0], m.x[0], m.vx[0], state.av_lc_length, neighbours, state.lane_width, self.rss("cancel")
        )
        return margins.min(axis=0)

    def planned_floor(self, t: float, state: PlanningState) -> np.ndarray:
        """Per lookahead sample from t: the least margin the active plan may show, min(0, its own
        planned margin then - `prediction_tolerance`); 0 (the RSS rule) past its prediction."""
        k = self.lookahead_samples(state)
        floor = np.zeros(k)
        own = self.active.rss_margins if self.active is not None else None
        if own is None:
            return floor
        index = round((t - self.active.t_plan) / state.dt) + np.arange(k)
        inside = index < own.size
        tolerance = self.settings["safety_check"]["prediction_tolerance"]
        floor[inside] = np.minimum(0.0, own[index[inside]] - tolerance)
        return floor

    def abort_plan(self, scene: Scene, lateral) -> ActivePlan | None:
        """A return to the origin lane centre: the shortest of `abort_durations` whose lateral
        quintic from the current (y, y', y'') keeps AV_LC's bounds and clear of the target-lane
        vehicles, with AV_LC on IDM behind its own leader (the simulator's model: it stops behind
        the stopped vehicles, and must not hit them), and that passes the `cancel` RSS check."""
        if abs(lateral[0]) > self.replan["abort_max_offset"]:
            return None
        settings = self.phase_settings(True, abs(lateral[0]))
        # back in its lane AV_LC may slow to a stop behind the stopped vehicles: no speed floor
        # and no distance bound; the stopped vehicles are checked by IDM's gap, not the ellipses
        settings["constraints"] = {**settings["constraints"], "v_min": 0.0, "distance_min": 0.0}
        state = planning_state(scene, self.config, settings, self.commitments)
        state = replace(state, lateral=np.asarray(lateral, float), target_y=0.0)
        gap_to_stopped = state.stage1_leader_x - state.stage1_leader_length - state.stage1.x
        if np.min(gap_to_stopped) < self.replan["abort_min_gap"]:
            return None
        others = [k for k, (name, _) in enumerate(CONSTRAINTS) if name != "collision_obstacle"]
        for duration in self.replan["abort_durations"]:
            motion = abort_motion(state, duration)
            ev = evaluate_motion(state, motion, settings)
            if np.all(ev.constraints[0, others] <= 0) and self.gap_check(state, ev, self.rss("cancel")).safe:
                self.revision += 1
                return self._motion_plan(state, motion, duration, ev, RETURN)
        return None

    def brake_plan(self, state: PlanningState) -> ActivePlan:
        """BRAKE: the lateral quintic to the target lane over the active plan's remaining time (at
        least `min_duration`) with AV_LC following the target-lane leader on IDM; a leader seen
        braking is taken to brake on to a standstill (`braking_on`), so that AV_LC stops behind
        it rather than easing off behind the recovery the leader's nominal model predicts."""
        duration = max(self.active.t_end - state.t0, self.replan["min_duration"])
        duration = np.ceil(duration / state.dt - 1e-9) * state.dt
        motion = follow_motion(replace(state, leader=braking_on(state.leader, state.dt)), duration)
        ev = evaluate_motion(state, motion, self.settings)
        return self._motion_plan(state, motion, duration, ev, FOLLOW)

    def _motion_plan(self, state: PlanningState, motion: Motion, duration: float, ev: Evaluation, kind: str):
        """A RETURN or FOLLOW plan from its motion: its quintics, duration and costs."""
        self.revision += 1
        return ActivePlan(
            self.revision, state.t0, state.t0, state.t0 + duration,
            np.array([0.0, duration, float(motion.vx[0, -1]), 0.0]),
            motion.x_coeffs[0], motion.y_coeffs[0], *(float(j) for j in ev.objectives[0]),
            kind=kind, rss_margins=self.own_margins(state, ev),
            commitment=commitment_from_evaluation(state, ev, 0, self.revision, joins=kind != RETURN),
        )  # fmt: skip

    # ------------------------------------------------------------------ bookkeeping

    def _advance_phase(self, t: float) -> None:
        a = self.active
        if a is None:
            return
        if self.phase == PREPARE and t >= a.t_start - 1e-9:
            self.phase = EXECUTE
        if self.phase == EXECUTE and t >= a.t_end - 1e-9:
            self.phase = DONE
        if self.phase == ABORTING and t >= a.t_end - 1e-9:
            self.phase, self.active = CANCELLED, None

    def _acceptable(self, result: PlanResult, state, settings, phase: str) -> tuple[bool, str, Evaluation | None]:
        """Whether the replan's selected plan may be taken, why not, and its evaluation."""
        if result.status != STATUS_OK:
            return False, f"replan infeasible ({result.reason})", None
        ev = evaluate(state, result.selected.decisions[None, :], settings)
        gaps = self.gap_check(state, ev, self.rss("prepare" if phase == PREPARE else "execution"))
        return (True, "", ev) if gaps.safe else (False, f"new plan fails the RSS check: {gaps.reason}", ev)

    def _take(self, result: PlanResult, state, action: str, reason: str, wall: float, ev=None) -> Decision:
        chosen = result.selected
        self.active = self._active_from(chosen.decisions, state, chosen.j_lc, chosen.j_tf, ev)
        self.unsafe_count = 0
        if action == SWITCH:
            self.switches += 1
        if self.phase == CANCELLED:
            self.phase = PREPARE
        return self._record(Decision(state.t0, action, self.phase, self.active, reason, wall, result))

    def _active_from(self, decisions, state: PlanningState, j_lc: float, j_tf: float, ev=None) -> ActivePlan:
        """The plan of `decisions` from `state`; `ev`: their evaluation, if made already (its
        motion and follower prediction; the constraints' settings do not enter them)."""
        if ev is None:
            ev = evaluate(state, np.asarray(decisions, float)[None, :], self.settings)
        self.revision += 1
        t_start = state.t0 + float(decisions[0])
        return ActivePlan(
            self.revision, state.t0, t_start, t_start + float(decisions[1]), np.asarray(decisions, float).copy(),
            ev.motion.x_coeffs[0], ev.motion.y_coeffs[0], float(j_lc), float(j_tf),
            rss_margins=self.own_margins(state, ev), commitment=commitment_from_evaluation(state, ev, 0, self.revision),
        )  # fmt: skip

    def _keep_population(self, result: PlanResult, state: PlanningState) -> None:
        self.population, self.population_state = result.population.copy(), state

    def _record(self, decision: Decision) -> Decision:
        if decision.result is not None:
            decision.planned_from, self.last_planned_from = self.last_planned_from, None
        self.log.append(decision)
        return decision


def _neighbours(state: PlanningState, ev: Evaluation, k: int) -> dict:
    """The RSS check's pairs over the first k samples of `ev`'s first candidate: the target-lane
    follower (as predicted for that candidate) and the vehicle ahead of the gap (as predicted,
    or braking on to a standstill if it is seen braking: `braking_on`)."""
    f = ev.followers
    leader = braking_on(state.leader, state.dt)
    return {
        f"vehicle {state.follower_ids[0]} (follower)": (f.x[0, :k, 0], f.v[0, :k, 0], state.follower_params.length[1]),
        f"vehicle {state.leader_id} (leader)": (leader.x[:k], leader.v[:k], state.leader_length),
    }


def abort_motion(state: PlanningState, duration: float) -> Motion:
    """AV_LC on IDM behind its own leader (the state's stage-1 prediction from now) while a
    lateral quintic takes it from (y, y', y'') to `state.end_y` in `duration`; one candidate."""
    dt, k_all = state.dt, state.steps + 1
    k_end = round(duration / dt)
    s1 = state.stage1
    y_coeffs = quintic_coefficients(*state.lateral, state.end_y, 0.0, 0.0, duration)[None, :]
    tau = np.minimum(dt * np.arange(k_all), duration)[None, :]
    lateral = derivative_table(y_coeffs[:, None, :], tau)[:, 0]  # (1, 4, K+1)
    after = np.arange(k_all)[None, :] > k_end
    y, vy, ay, jy = (np.where(after, value, lateral[:, d]) for d, value in enumerate((state.end_y, 0.0, 0.0, 0.0)))
    x_coeffs = quintic_coefficients(s1.x[0], s1.v[0], s1.a[0], s1.x[k_end], s1.v[k_end], s1.a[k_end], duration)
    return Motion(
        s1.x[None, :], y, s1.v[None, :], vy, s1.a[None, :], ay, s1.jerk[None, :], jy,
        np.array([0]), np.array([k_end]), x_coeffs[None, :], y_coeffs, s1.x[:1].copy(),
        np.array([s1.x[k_end] - s1.x[0]]),
    )  # fmt: skip


BRAKING_SEEN = 0.5  # m/s^2: a leader decelerating harder than this is seen braking (`braking_on`)


def braking_on(track: Track, dt: float) -> Track:
    """A predicted leader track as RSS's proper response assumes the front car: if it is seen
    braking now (a[0] < -BRAKING_SEEN), it keeps that deceleration until it stands, then stands;
    otherwise the track as predicted."""
    decel = -float(track.a[0])
    if decel <= BRAKING_SEEN:
        return track
    t = dt * np.arange(track.x.size)
    stop = float(track.v[0]) / decel
    moving = t < stop
    tau = np.minimum(t, stop)
    x = track.x[0] + track.v[0] * tau - 0.5 * decel * tau * tau
    v = np.where(moving, track.v[0] - decel * t, 0.0)
    a = np.where(moving, -decel, 0.0)
    return Track(x, v, a, np.zeros_like(x))


def follow_motion(state: PlanningState, duration: float) -> Motion:
    """AV_LC on IDM behind the target-lane leader's predicted track (AV_LC's own controller:
    the RSU's AV model, whose deceleration is bounded by the emergency deceleration) while a
    lateral quintic takes it from (y, y', y'') to the target lane centre; one candidate."""
    lead = state.leader
    p = state.av_lc_params
    start = PlatoonState(state.t0, *(np.array([[q0, q1]]) for q0, q1 in (
        (lead.x[0], state.stage1.x[0]), (lead.v[0], state.stage1.v[0]), (lead.a[0], state.stage1.a[0]),
        (lead.jerk[0], state.stage1.jerk[0]))))  # fmt: skip
    x, v, a, jerk = run_with_prescribed_leader(
        start, p, np.array([-1, 0]), state.dt, lead.x[None, :], lead.v[None, :], lead.a[None, :]
    )
    a, jerk = (np.concatenate([q, q[:, -1:]], axis=1)[:, :, 1] for q in (a, jerk))
    following = Track(x[0, :, 1], v[0, :, 1], a[0], jerk[0])
    motion = abort_motion(replace(state, stage1=following, target_y=state.lane_width), duration)
    return motion


def lateral_from_states(y: float, heading: float, vx: float, ax: float, heading_before: float, dt: float):
    """AV_LC's (y, y', y'') from what two consecutive traffic states carry: y' = x' tan(phi) and
    y'' = x'' tan(phi) + x' phi' / cos^2(phi), phi' from the heading's change over dt."""
    yaw_rate = (heading - heading_before) / dt
    return float(y), vx * math.tan(heading), ax * math.tan(heading) + vx * yaw_rate / math.cos(heading) ** 2


def _since(started: float) -> float:
    return time.perf_counter() - started
