"""The node graph's closed loop offline: simulator step, MPC tracker and bicycle plant, no DDS.

What the three nodes do each step, without messages: `vehicle_sim.run.SceneSimulator`
steps the traffic; from t_start AV_LC is the bicycle model (`vehicle_sim.bicycle`) driven by
the LTV-MPC (`mpc_tracker.mpc.LtvMpc`) along the plan's reference
(`mpc_tracker.reference.reference_from_quintic`), which takes over from IDM's acceleration
at the switch, as `mpc_tracker.service.TrackerService` and `vehicle_sim.lockstep.Lockstep`
do. Campaigns run this thousands of times; the node graph test holds the graph to it.
`receding_run` is the same loop with the receding-horizon RSU (`rsu_planner.receding`)
replanning every `replan.interval` of sim time from what it observes, each decision taking
effect `replan.latency` after the state it was made from.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from mpc_tracker.mpc import LtvMpc
from mpc_tracker.reference import reference_from_quintic
from rsu_planner.receding import ABORT, BRAKE, CANCEL, CANCELLED, PLAN, SWITCH, RecedingPlanner, lateral_from_states
from rsu_planner.settings import prediction_drivers
from rsu_planner.trajectory import lane_change_motion
from vehicle_sim.engines import close_simulator, scene_simulator
from vehicle_sim.onboard_guard import GuardSettings, guard_command
from vehicle_sim.replan_events import RETURNED, apply_decision, settle_lane_change
from vehicle_sim.road import lane_y, settled_in_lane
from vehicle_sim.run import SceneSimulator
from vehicle_sim.scenario import ORIGIN_LANE, TARGET_LANE, scene_from_vehicles

from lc_ros import messages
from paretolane.offline.v2x_link import REPLAN, REQUEST, StepLink
from paretolane.recording.runlog import GuardEvent, RunLog
from vehicle_sim import bicycle


class TrackedRun:
    """The loop both runs share: the simulator stepped with AV_LC, from its lane-change start,
    as the bicycle plant driven by the MPC along `reference`; every step recorded. The
    scenario's `backend` steps the traffic (a SUMO run ends with `close`)."""

    def __init__(self, scene, config: dict, mpc_settings: dict, t_end: float):
        self.scene, self.config, self.s = scene, config, mpc_settings
        self.sim = scene_simulator(scene, config)
        self.mpc = LtvMpc(mpc_settings)
        self.steps = round((t_end - self.sim.t0) / config["dt"])
        n = scene.state.x.shape[0]
        self.x, self.v, self.a, self.jerk = (np.empty((self.steps + 1, n)) for _ in range(4))
        self.y_av_lc, self.heading = np.zeros(self.steps + 1), np.zeros(self.steps + 1)
        self.lanes = np.empty((self.steps + 1, n), dtype=scene.lanes.dtype)  # a joiner changes lane
        self.vehicle = None  # AV_LC's bicycle state (front x, y, heading, speed) from t_start
        self.guard = GuardSettings.of(mpc_settings)
        self.guard_events: list[GuardEvent] = []  # the steps the onboard layer bounded the command
        self.record(0)

    def record(self, k: int) -> None:
        s = self.sim.state
        self.x[k], self.v[k], self.a[k], self.jerk[k] = s.x, s.v, s.a, s.jerk
        self.lanes[k] = self.sim.scene.lanes
        self.y_av_lc[k] = self.sim.y_av_lc
        self.heading[k] = 0.0 if self.vehicle is None or self.sim.finished else self.vehicle[2]

    def step(self, k: int, reference) -> None:
        """Step k -> k + 1: the tracker and the plant in stage 2 (from IDM's state at the switch)."""
        sim, s = self.sim, self.s
        av_lc = None
        if sim.in_stage2():
            i = self.scene.av_lc
            if self.vehicle is None:  # the switch: from IDM's state and acceleration
                self.vehicle = np.array([sim.state.x[i], 0.0, 0.0, sim.state.v[i]])
                self.mpc.take_over(float(sim.state.a[i]))
            # the tracker sees what a TrafficState carries: x, y, heading and the longitudinal speed
            seen = np.array([*self.vehicle[:3], sim.state.v[i]])
            command = self.mpc.control(seen, reference.window(sim.t, s["prediction_horizon"] + 1, s["sample_time"]))
            accel = self._guarded(command.accel)
            self.vehicle = bicycle.step(self.vehicle, accel, command.steer, s["wheelbase"], self.config["dt"])
            av_lc = (self.vehicle[0], self.vehicle[1], self.vehicle[3] * math.cos(self.vehicle[2]), accel)
        sim.advance(av_lc)
        self.record(k + 1)

    def _guarded(self, accel: float) -> float:
        """The MPC's command through the onboard layer (`vehicle_sim.onboard_guard`), as the tracker applies it."""
        sim, i = self.sim, self.scene.av_lc
        y = lane_y(sim.scene.lanes, self.config["lane_change"]["lane_width"])
        y[i] = self.vehicle[1]
        heading = np.zeros_like(y)
        heading[i] = self.vehicle[2]
        p = sim.scene.params
        action = guard_command(accel, i, sim.state.x, y, heading, sim.state.v, sim.state.a, p.length, p.width,
                               self.config["lane_change"]["lane_width"], self.guard)  # fmt: skip
        if action.acted:
            self.mpc.applied(action.accel)
            ahead = int(sim.scene.ids[action.vehicle])
            self.guard_events.append(GuardEvent(sim.t, int(sim.scene.ids[i]), action.kind, action.planned,
                                                action.accel, ahead, action.gap))  # fmt: skip
        return action.accel

    def settled(self, centre: float) -> bool:
        """AV_LC's plant has reached the lane centred at `centre` (vehicle_sim.road.settled_in_lane)."""
        return self.vehicle is not None and settled_in_lane(
            self.vehicle[1], self.vehicle[2], centre, self.config["lane_change"]
        )

    def close(self) -> None:
        close_simulator(self.sim)

    def log(self, plan) -> RunLog:
        t = self.sim.t0 + self.config["dt"] * np.arange(self.steps + 1)
        log = scene_log(
            self.scene, self.config, t, self.x, self.v, self.a, self.jerk, self.y_av_lc, plan, self.heading, self.lanes
        )
        log.guard = list(self.guard_events)
        return log


def closed_loop_run(
    scene, config: dict, state, decisions, mpc_settings: dict, t_end: float, arm=None, follow_after: bool = False
) -> RunLog:
    """The scene from its t0 to t_end with AV_LC tracking the plan of `decisions` (wait,
    duration, v_end, offset) as planned from `state`; every vehicle's arrays as a RunLog.
    `arm(sim, t_start)`, if given, sets up a fault once the execution point is known. After
    t_end AV_LC keeps the plan's lane and speed (the node graph's tracker holds it), or, with
    `follow_after`, follows the vehicle ahead on IDM (`SceneSimulator.finish_lane_change`)."""
    decisions = np.asarray(decisions, float)
    motion = lane_change_motion(state, decisions[None, :])
    t_start, duration = state.t0 + decisions[0], decisions[1]
    reference = reference_from_quintic(
        motion.x_coeffs[0], motion.y_coeffs[0], t_start, t_start + duration, mpc_settings["sample_time"],
        mpc_settings["wheelbase"], hold_after=t_end - t_start - duration,
    )  # fmt: skip
    run = TrackedRun(scene, config, mpc_settings, t_end)
    sim = run.sim
    try:
        sim.schedule_lane_change(t_start)
        if arm is not None:
            arm(sim, t_start)
        width = config["lane_change"]["lane_width"]
        for k in range(run.steps):
            if follow_after and not sim.finished and sim.t >= t_start + duration - 1e-9 and run.settled(width):
                sim.finish_lane_change(width)
            run.step(k, reference)
    finally:
        run.close()
    return run.log(plan_record(state.t0, t_start, duration, motion))


def observed_scene(scene, sim: SceneSimulator, drivers: dict, stage1_leader: str, radius: float = 0.0):
    """What the RSU observes of the simulated world now: every vehicle's state and size (AV_LC
    reported in its origin lane: the lane it changes from), no driver parameters."""
    lanes = sim.scene.lanes.copy()  # the sim's: a joiner changes lane
    lanes[scene.av_lc] = ORIGIN_LANE
    s = sim.state
    p = scene.params
    t = messages.seconds_from_ns(messages.ns_from_seconds(sim.t))  # the stamp a TrafficState carries
    return scene_from_vehicles(
        t, scene.ids, lanes, scene.roles, s.x, s.v, s.a, s.jerk, p.length, p.width,
        int(scene.ids[scene.av_lc]), TARGET_LANE, drivers, stage1_leader, radius,
    )  # fmt: skip


def receding_run(
    scene, config: dict, settings: dict, mpc_settings: dict, t_end: float, arm=None, first_plan=None, link=None
) -> tuple[RunLog, RecedingPlanner]:
    """The scene from its t0 to t_end under the receding-horizon RSU: (RunLog, RecedingPlanner).

    The first plan is the plan-once RSU's (cold, at t0); from then on every `replan.interval`
    the planner sees the observed state and decides, and its decision acts `replan.latency`
    later: a new reference for the tracker (no reset: the command continues), a new
    execution point, a cancel (AV_LC keeps its lane on IDM) or an abort (the tracker steers
    back along the return path while the longitudinal reference is IDM's behind the stopped
    vehicles; at its end AV_LC is on IDM in its lane again). Past the active plan's t_end AV_LC
    follows the vehicle ahead on IDM (`follow_after`). `arm` as in `closed_loop_run`,
    with the first plan's execution point; `first_plan`: the plan-once RSU's PlanResult from
    this scene, if made already (the same as the planner would make). `link`
    (paretolane.offline.v2x_link.StepLink) carries the requests and answers late or not at all;
    None: the ideal link (`replan.latency` from a replan's state to its use). With
    `replan.interval` 0 it is the plan-once RSU over that link."""
    r = settings["replan"]
    dt, sample, wheelbase = config["dt"], mpc_settings["sample_time"], mpc_settings["wheelbase"]
    drivers, stage1_leader = prediction_drivers(settings), config["lane_change"]["stage1_leader"]
    radius = settings["selection_radius"]
    link = StepLink(dt, r["latency"]) if link is None else link
    planner = RecedingPlanner(config, settings)
    run = TrackedRun(scene, config, mpc_settings, t_end)
    sim = run.sim
    try:
        reference = current = executed = None

        def use(plan) -> None:
            nonlocal reference, current
            current = plan
            reference = reference_from_quintic(
                plan.x_coeffs, plan.y_coeffs, plan.t_start, plan.t_end, sample, wheelbase, hold_after=t_end - plan.t_end
            )
            apply_decision(sim, sim.t, plan.t_start)

        every = round(r["interval"] / dt) if r["interval"] > 0 else 0
        counts, ask_at, taken, sent, newest, answered = link.counts, 0, False, 0, -1, -1
        # (step it is taken, request number, kind, the RSU's view when it was sent, lateral state, step sent,
        # s from t0 it arrived):
        # the RSU plans from its view at the request's stamp, as the node graph's planner does
        to_rsu: list[tuple] = []
        to_vehicle: list[tuple] = []  # (step it arrives, request number, kind, decision: its plan the active one)
        width = config["lane_change"]["lane_width"]
        for k in range(run.steps):
            due = None if taken else REQUEST if ask_at == k else None
            if taken and every and k > 0 and k % every == 0 and not sim.finished:
                due = REPLAN
            if due is not None:
                if due == REQUEST:
                    ask_at = None if link.retry_steps is None else k + link.retry_steps
                if (arrives := link.send_request(k, due)) is not None:
                    observed = observed_scene(scene, sim, drivers, stage1_leader, radius)
                    i = scene.av_lc  # what the RSU reads from this state and the one before (heading's rate)
                    lateral = None if due == REQUEST else lateral_from_states(
                        run.y_av_lc[k], run.heading[k], sim.state.v[i], sim.state.a[i], run.heading[k - 1], dt
                    )  # fmt: skip
                    to_rsu.append((link.step_of(arrives), sent, due, observed, lateral, k, arrives))
                sent += 1
            for _, number, kind, observed, lateral, stamp, reached in _arrived(to_rsu, k):
                if number < answered:  # older than one answered already: the planner's time runs forward
                    counts.late += 1
                    continue
                answered = number
                if kind == REQUEST:
                    decision = planner.start(observed, first_plan if stamp == 0 else None)
                else:
                    decision = planner.update(observed, lateral)
                if (arrives := link.send_answer(reached, kind)) is not None:
                    to_vehicle.append((arrives, number, kind, decision))
            for _, number, kind, decision in _arrived(to_vehicle, k):
                if number < newest or (kind == REQUEST and taken):
                    counts.late += 1
                    continue
                if kind == REQUEST:
                    if decision.plan is None:  # no feasible plan: asked again at ask_at
                        continue
                    if decision.plan.t_start < sim.t - link.late_start - 1e-9:  # its execution point has passed
                        counts.stale += 1
                        ask_at = k + 1
                        continue
                    newest, taken, counts.first_plan_at = number, True, sim.t
                    counts.started_late = max(0.0, sim.t - decision.plan.t_start)
                    use(decision.plan)
                    if arm is not None:
                        arm(sim, decision.plan.t_start)
                    continue
                newest = number
                if decision.action in (PLAN, SWITCH, ABORT, BRAKE):
                    use(decision.plan)
                elif decision.action == CANCEL and apply_decision(sim, sim.t, None):
                    reference = current = None
                elif current is None:
                    continue
                elif decision.plan is not None and decision.plan.revision != current.revision:
                    counts.repaired += 1  # an answer of no change names the plan a lost one brought
                    use(decision.plan)
                elif decision.plan is None and decision.phase == CANCELLED and apply_decision(sim, sim.t, None):
                    counts.repaired += 1  # the cancel a lost answer brought
                    reference = current = None
            if current is not None:
                end_reached = sim.t >= current.t_end - 1e-9
                if settle_lane_change(sim, sim.t, end_reached, current.aborting, run.settled, width) == RETURNED:
                    run.vehicle, reference, current = None, None, None
            run.step(k, reference)
            if executed is None and run.vehicle is not None:
                executed = current
    finally:
        run.close()
    plan = None
    if executed is not None:  # the log's plan: the one the lane change started on (its t_start)
        motion = SimpleNamespace(x_coeffs=[executed.x_coeffs], y_coeffs=[executed.y_coeffs])
        plan = plan_record(executed.t_plan, executed.t_start, executed.t_end - executed.t_start, motion)
    return run.log(plan), planner


def _arrived(queue: list[tuple], k: int) -> list[tuple]:
    """The messages of `queue` that have arrived by step k, taken out, in the order they arrive
    (then the order they were sent)."""
    arrived = sorted((item for item in queue if item[0] <= k), key=lambda item: item[:2])
    queue[:] = [item for item in queue if item[0] > k]
    return arrived


def plan_record(t0: float, t_start: float, duration: float, motion) -> SimpleNamespace:
    """The fields of an OK lc_msgs/LaneChangePlan that the log readers use, for an offline run."""
    return SimpleNamespace(
        status=0,
        t0=t0,
        t_start=t_start,
        t_end=t_start + duration,
        duration=duration,
        x_coeffs=list(motion.x_coeffs[0]),
        y_coeffs=list(motion.y_coeffs[0]),
    )


def scene_log(scene, config: dict, t, x, v, a, jerk, y_av_lc, plan, heading=None, lanes=None) -> RunLog:
    """An offline run's arrays as the RunLog a recording gives: every other vehicle on its
    lane's centre (`lanes` (k, n) per step, default the scene's), AV_LC at y_av_lc and on the
    target lane once past half a lane (as the simulator node reports it)."""
    i = scene.av_lc
    lane_width = config["lane_change"]["lane_width"]
    lanes = scene.lanes[None, :].repeat(len(t), 0) if lanes is None else lanes.copy()
    y = lane_y(lanes, lane_width)
    y[:, i] = y_av_lc
    lanes[:, i] = np.where(np.abs(y_av_lc) > lane_width / 2, TARGET_LANE, scene.lanes[i])
    headings = np.zeros_like(x)
    if heading is not None:
        headings[:, i] = heading
    return RunLog(
        t=t,
        wall=t,
        ids=scene.ids.copy(),
        roles=scene.roles.copy(),
        lanes=lanes,
        x_front=x,
        y_front=y,
        heading=headings,
        v=v,
        a=a,
        jerk=jerk,
        length=scene.params.length.copy(),
        width=scene.params.width.copy(),
        plan=plan,
    )
