"""The peers in the offline closed loop (`closed_loop.TrackedRun`: simulator step, MPC tracker,
bicycle plant, onboard safety layer), on the same scenes and drivers as the RSU's arms.

- `mobil_run`: AV_LC on IDM in its lane, MOBIL (`vehicle_sim.mobil`) asked every step from
  what the car observes (every vehicle's state, the classes' nominal parameters); when it
  says change, a quintic lane change of `mobil.duration` starts at once from the state then
  (`rsu_planner.trajectory.lane_change_motion`, wait 0), to the new leader's speed (AV_LC's
  desired speed with no leader, never above it).
- `frenet_run`: CommonRoad's reactive planner (`peers.frenet`) drives AV_LC from t0, a new
  plan every `frenet.replan_every` steps from the state then; when it finds none the tracker
  keeps the last one (lane keeping past its end); with none at all, AV_LC brakes in its lane
  at the tracker's fallback deceleration. Its lane change counts as started when AV_LC's body
  reaches the lane line (lateral offset (lane width - its width) / 2: a drift inside its lane
  is no lane change); the target lane's follower reacts from then (the scenario's t_start
  rule; the lateral_overlap and t0 rules as the scenario says).

Both enter the gap AV_LC is beside when it goes (`SceneSimulator.insert_beside`), not a gap
chosen beforehand, and hand AV_LC back to IDM in the target lane once its plant has settled
there, as the RSU's arms do with car following after t_end.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
from mpc_tracker.reference import Reference, reference_from_quintic
from rsu_planner.settings import prediction_drivers
from rsu_planner.state import planning_state
from rsu_planner.trajectory import lane_change_motion
from vehicle_sim.mobil import MobilSettings, mobil_verdict
from vehicle_sim.parameters import AV
from vehicle_sim.road import lane_y
from vehicle_sim.scenario import ORIGIN_LANE, TARGET_LANE, as_observed

from paretolane.offline.closed_loop import TrackedRun, observed_scene
from paretolane.recording.runlog import RunLog


@dataclass
class PeerRun:
    log: RunLog
    t_start: float | None  # when the lane change started (None: never)
    plan_times: list[float] = field(default_factory=list)  # wall time of each decision or plan (s)
    failures: int = 0  # plans the peer did not find
    reason: str = ""  # the last failure's reason


def _started_record(t0: float, t_start: float | None, t_end: float):
    """The RunLog's plan fields the readers use (J's insertion time), for a peer's lane change."""
    if t_start is None:
        return None
    return SimpleNamespace(
        status=0, t0=t0, t_start=t_start, t_end=t_end, duration=t_end - t_start, x_coeffs=[], y_coeffs=[]
    )


def mobil_run(scene, config: dict, settings: dict, mpc: dict, t_end: float, mobil: dict, politeness: float) -> PeerRun:
    """The scene from t0 to t_end with MOBIL (politeness p) deciding when AV_LC goes."""
    rule = MobilSettings(politeness, mobil["safe_decel"], mobil["threshold"])
    duration = mobil["duration"]
    drivers, stage1_leader = prediction_drivers(settings), config["lane_change"]["stage1_leader"]
    known = as_observed(scene, drivers).params  # what the car knows: sizes, the classes' nominal values
    known.model = known.model.copy()
    known.model[scene.av_lc] = AV  # itself: IDM, as it drives in its lane
    width = config["lane_change"]["lane_width"]
    run = TrackedRun(scene, config, mpc, t_end)
    sim, i = run.sim, scene.av_lc
    sim.insert_beside = True
    reference, t_start, times, last = None, None, [], ""
    try:
        for k in range(run.steps):
            if t_start is None:
                started = time.perf_counter()
                lanes = sim.scene.lanes.copy()
                lanes[i] = ORIGIN_LANE
                s = sim.state
                verdict = mobil_verdict(i, s.x, s.v, s.a, lanes, TARGET_LANE, known, rule)
                times.append(time.perf_counter() - started)
                last = verdict.reason
                if verdict.change:
                    state = planning_state(
                        observed_scene(scene, sim, drivers, stage1_leader, settings["selection_radius"]),
                        config,
                        settings,
                    )
                    desired = float(known.desired_speed[i])
                    v_end = min(float(s.v[verdict.new_leader]), desired) if verdict.new_leader >= 0 else desired
                    motion = lane_change_motion(state, np.array([[0.0, duration, v_end, 0.0]]))
                    t_start = sim.t
                    reference = reference_from_quintic(
                        motion.x_coeffs[0], motion.y_coeffs[0], t_start, t_start + duration, mpc["sample_time"],
                        mpc["wheelbase"], hold_after=t_end - t_start - duration,
                    )  # fmt: skip
                    sim.schedule_lane_change(t_start)
            elif not sim.finished and sim.t >= t_start + duration - 1e-9 and run.settled(width):
                sim.finish_lane_change(width)
            run.step(k, reference)
    finally:
        run.close()
    log = run.log(_started_record(sim.t0, t_start, (t_start or 0.0) + duration))
    return PeerRun(log, t_start, times, reason="" if t_start is not None else f"MOBIL's last verdict: {last}")


def line_offset(config: dict, width: float) -> float:
    """AV_LC's lateral offset (m) at which its body (of `width`) reaches the lane line."""
    return (config["lane_change"]["lane_width"] - width) / 2


def frenet_config(config: dict, width: float) -> dict:
    """The scenario for a Frenet run: its follower reacts when the lane change starts, which for a
    planner without an execution point is the moment AV_LC's body reaches the lane line."""
    lc = config["lane_change"]
    if lc["insertion_rule"] != "t_start":
        return config
    return {**config, "lane_change": {**lc, "insertion_rule": "lateral_overlap",
                                      "insertion_lateral_offset": line_offset(config, width)}}  # fmt: skip


def frenet_run(scene, config: dict, settings: dict, mpc: dict, t_end: float, frenet: dict, planner) -> PeerRun:
    """The scene from t0 to t_end with `planner` (a peers.frenet.FrenetPlanner) driving AV_LC."""
    from paretolane.peers.commonroad_scene import Snapshot

    start = line_offset(config, float(scene.params.width[scene.av_lc]))
    config = frenet_config(config, float(scene.params.width[scene.av_lc]))
    desired = float(as_observed(scene, prediction_drivers(settings)).params.desired_speed[scene.av_lc])
    width = config["lane_change"]["lane_width"]
    run = TrackedRun(scene, config, mpc, t_end)
    sim, i = run.sim, scene.av_lc
    sim.insert_beside = True
    sim.schedule_lane_change(sim.t0)  # the planner drives AV_LC from t0
    result = PeerRun(None, None)
    reference = None
    try:
        for k in range(run.steps):
            if not sim.finished and k % frenet["replan_every"] == 0:
                s, p = sim.state, scene.params
                y = lane_y(sim.scene.lanes, width)
                heading, yaw_rate = np.zeros_like(y), np.zeros_like(y)
                v = s.v.copy()
                if run.vehicle is not None:  # AV_LC's plant: its y, heading, yaw rate and speed along the heading
                    y[i], heading[i], v[i] = run.vehicle[1], run.vehicle[2], run.vehicle[3]
                    yaw_rate[i] = (run.heading[k] - run.heading[k - 1]) / sim.dt if k else 0.0
                else:
                    y[i] = 0.0
                snapshot = Snapshot(scene.ids, s.x.copy(), y, heading, v, s.a.copy(), p.length, p.width, yaw_rate)
                plan = planner.plan(snapshot, i, sim.t, desired)
                result.plan_times.append(plan.wall_time)
                if plan.reference is not None:
                    reference = plan.reference
                else:
                    result.failures += 1
                    result.reason = f"last failure: {plan.reason}"
                    if reference is None:
                        reference = braking_reference(sim.t, float(s.x[i]), float(y[i]), float(v[i]),
                                                      mpc["fallback"]["brake_decel"], t_end)  # fmt: skip
            if result.t_start is None and abs(sim.y_av_lc) >= start:
                result.t_start = sim.t
            if not sim.finished and result.t_start is not None and run.settled(width):
                sim.finish_lane_change(width)
            run.step(k, reference)
    finally:
        run.close()
    result.log = run.log(None)
    if result.t_start is not None:  # the lane change ends where the plant settles in the target lane
        result.log.plan = _started_record(sim.t0, result.t_start, _settled_time(result.log, width, config))
    return result


def _settled_time(log: RunLog, width: float, config: dict) -> float:
    """The first time AV_LC's recorded y is within the arrival offset of the target lane's centre."""
    y = log.y_front[:, log.column(0)]
    near = np.flatnonzero(np.abs(y - width) <= config["lane_change"]["arrival_offset"])
    return float(log.t[near[0]]) if near.size else float(log.t[-1])


def braking_reference(t: float, x: float, y: float, v: float, decel: float, t_end: float, dt: float = 0.1):
    """Lane keeping at y from (x, v), braking at `decel` to a standstill: the tracker's reference
    when a planner has never given one."""
    tau = dt * np.arange(round((t_end - t) / dt) + 1)
    stop = v / decel if decel > 0 else np.inf
    moving = np.minimum(tau, stop)
    speed = np.maximum(v - decel * moving, 0.0)
    return Reference(
        t=t + tau,
        x=x + v * moving - decel * moving**2 / 2,
        y=np.full_like(tau, y),
        heading=np.zeros_like(tau),
        v=speed,
        a=np.where(tau < stop, -decel, 0.0),
        steer=np.zeros_like(tau),
    )
