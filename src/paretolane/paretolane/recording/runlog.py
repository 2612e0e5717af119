"""Read a recorded run (MCAP) back into arrays, and the costs the vehicles actually incurred."""

from __future__ import annotations

import struct
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError
from lc_ros.messages import front_bumper, ns_from_stamp, seconds_from_ns
from rsu_planner.evaluation import safety_cost, weighted_terms
from rsu_planner.state import follower_weights
from vehicle_sim.scenario import ROLE_AV_LC, ROLE_OBSTACLE, TARGET_LANE

from lc_ros import qos

PER_STEP = ("t", "wall", "lanes", "x_front", "y_front", "heading", "v", "a", "jerk")  # RunLog's (k, ...) fields


@dataclass(frozen=True)
class GuardEvent:
    """A step at which the onboard safety layer (vehicle_sim.onboard_guard) bounded a lane changer's command."""

    t: float  # s, the state the command answers
    vehicle_id: int
    kind: int  # vehicle_sim.onboard_guard.GUARD_SAFE_SPEED or GUARD_EMERGENCY
    planned: float  # m/s^2, the tracker's command
    applied: float  # m/s^2, the command after the layer
    ahead_id: int  # the vehicle ahead that bounded it
    gap: float  # m, net gap to it


@dataclass(kw_only=True)
class RunLog:
    """Every recorded TrafficState as arrays (k steps x n vehicles, ordered by id), plus the plan."""

    t: np.ndarray  # s (sim time)
    wall: np.ndarray  # s, receive time of each state (log_time)
    ids: np.ndarray
    roles: np.ndarray
    lanes: np.ndarray  # (k, n)
    x_front: np.ndarray
    y_front: np.ndarray
    heading: np.ndarray
    v: np.ndarray
    a: np.ndarray
    jerk: np.ndarray
    length: np.ndarray  # (n,)
    width: np.ndarray  # (n,)
    plan: object | None = None  # the first plan of the (last) manoeuvre; a replan's answers are in `plans`
    plans: list = field(default_factory=list)  # every /rsu/plan message, in order
    front: object | None = None
    commands: list = field(default_factory=list)  # (t, accel, steer, vehicle id)
    drivers: dict | None = None  # vehicle id -> {parameter: value}, the simulator's true drivers
    engine: str = ""  # the traffic engine that drove them (DriverTable.engine; '' in older recordings)
    counts: dict = field(default_factory=dict)
    guard: list = field(default_factory=list)  # GuardEvent: every command the onboard layer bounded
    truncated: bool = False  # the file had no summary (recorder killed, disk full): read up to its last chunk

    def column(self, vehicle_id: int) -> int:
        return int(np.flatnonzero(self.ids == vehicle_id)[0])


@contextmanager
def unreadable_mcap_as_config_error(path: Path):
    """A truncated, corrupt or empty MCAP file becomes one ConfigError naming the file (exit 2)."""
    from mcap.exceptions import McapError

    try:
        yield
    except BrokenPipeError:  # our output's reader went away (`| head`): not the file's fault
        raise
    except (McapError, OSError, EOFError, struct.error) as error:
        detail = str(error) or "the file ends before its records do"
        raise ConfigError(f"{path}: not a readable MCAP file ({type(error).__name__}: {detail})") from None


def read_run(path: Path) -> RunLog:
    """Decode a run's MCAP with the mcap reader and the ROS 2 decoder."""
    from mcap_ros2.decoder import DecoderFactory

    from paretolane.recording.reader import open_reader

    states, plan, front, commands, counts, drivers, plans, guard = [], None, None, [], {}, None, [], []
    engine = ""
    with Path(path).open("rb") as stream:
        reader = open_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == qos.TOPIC_STATE:
                states.append((message.log_time, decoded))
            elif channel.topic == qos.TOPIC_PLAN:
                plans.append(decoded)
                if getattr(decoded, "action", "") in ("", "plan"):  # a manoeuvre's first plan, not a replan
                    plan = decoded
            elif channel.topic == qos.TOPIC_FRONT:
                front = decoded
            elif channel.topic == qos.TOPIC_DRIVERS:
                names, width = list(decoded.names), len(decoded.names)
                drivers = {
                    int(vehicle_id): dict(zip(names, decoded.values[k * width : (k + 1) * width], strict=True))
                    for k, vehicle_id in enumerate(decoded.ids)
                }
                engine = getattr(decoded, "engine", "")
            elif channel.topic == qos.TOPIC_CONTROL:
                t_command = seconds_from_ns(ns_from_stamp(decoded.header.stamp))
                commands.append((t_command, decoded.acceleration, decoded.steering_angle, decoded.vehicle_id))
                if getattr(decoded, "guard", 0):  # a recording from before the layer has no such field
                    guard.append(GuardEvent(t_command, decoded.vehicle_id, decoded.guard,
                                            decoded.planned_acceleration, decoded.acceleration,
                                            decoded.guard_vehicle_id, decoded.guard_gap))  # fmt: skip
        truncated = reader.truncated
    if not states:
        raise ConfigError(f"{path}: no {qos.TOPIC_STATE} messages")
    # vehicles may enter during the run (AV_LC and the stopped vehicles at t0): NaN before they exist
    ids = np.array(sorted({v.id for _, msg in states for v in msg.vehicles}))
    k, n = len(states), len(ids)
    arrays = {name: np.full((k, n), np.nan) for name in ("x", "y", "heading", "v", "a", "jerk")}
    arrays["lane"] = np.full((k, n), -1.0)
    length, width = np.zeros(n), np.zeros(n)
    roles = np.zeros(n, dtype=int)
    position = {int(vehicle_id): j for j, vehicle_id in enumerate(ids)}
    for row, (_, msg) in enumerate(states):
        for vehicle in msg.vehicles:
            j = position[vehicle.id]
            for name in arrays:
                arrays[name][row, j] = getattr(vehicle, name)
            length[j], width[j] = vehicle.length, vehicle.width
            if roles[j] != ROLE_AV_LC:  # a lane changer stays one after it is handed back (an AV then)
                roles[j] = vehicle.role
    t = np.array([seconds_from_ns(ns_from_stamp(msg.header.stamp)) for _, msg in states])
    wall = np.array([seconds_from_ns(log_time) for log_time, _ in states])
    x_front, y_front = front_bumper(arrays["x"], arrays["y"], arrays["heading"], length)
    return RunLog(
        truncated=truncated,
        t=t,
        wall=wall,
        ids=ids,
        roles=roles,
        lanes=arrays["lane"].astype(int),
        x_front=x_front,
        y_front=y_front,
        heading=arrays["heading"],
        v=arrays["v"],
        a=arrays["a"],
        jerk=arrays["jerk"],
        length=length,
        width=width,
        plan=plan,
        plans=plans,
        front=front,
        commands=commands,
        counts=counts,
        drivers=drivers,
        engine=engine,
        guard=guard,
    )


@dataclass(kw_only=True)
class RealisedCosts:
    j_lc: float
    j_tf: float
    follower_ids: np.ndarray
    per_step_lc: np.ndarray  # (k, 3): comfort, efficiency, safety (normalised, weighted)
    per_step_tf: np.ndarray  # (k, m, 3), before the omega weights
    t: np.ndarray
    first_follower_gap: np.ndarray  # net gap of follower 1 to its leader (AV_LC once inserted), every row from t_from


def realised_costs(
    log: RunLog,
    settings: dict,
    av_desired_speed: float,
    desired_speeds: dict[int, float],
    t_from: float,
    t_to: float,
    av_lc_id: int = 0,
) -> RealisedCosts:
    """J_LC and J_TF (eq. 19-20, summed times dt like the planner) from what was recorded.

    AV_LC's jerk is the norm of the finite-difference jerks of its recorded longitudinal
    acceleration and lateral position; the followers' jerk is their model's. Leaders are
    re-derived per step from the lanes and positions (AV_LC counts once it is on the
    target lane or the lane change has started).
    """
    costs = settings["costs"]
    first = int(np.flatnonzero(log.t >= t_from - 1e-9)[0])
    if first:  # rows before t_from (e.g. published before t0, without AV_LC) take no part
        log = replace(log, **{name: getattr(log, name)[first:] for name in PER_STEP})
    window = (log.t >= t_from - 1e-9) & (log.t <= t_to + 1e-9)
    t = log.t[window]
    dt = float(np.median(np.diff(log.t))) if len(log.t) > 1 else 0.1
    i = log.column(av_lc_id)
    start = int(np.flatnonzero(window)[0])
    target = [j for j in range(len(log.ids)) if log.lanes[start, j] == TARGET_LANE and log.roles[j] != ROLE_AV_LC]
    x0 = log.x_front[start]
    behind = sorted((j for j in target if x0[j] < x0[i]), key=lambda j: -x0[j])
    ahead = sorted((j for j in target if x0[j] >= x0[i]), key=lambda j: x0[j])
    m = min(settings["followers"], len(behind))
    followers = behind[:m]
    weights = follower_weights(log.v[start, followers], x0[followers], log.v[start, i], x0[i])
    t_start = log.plan.t_start if log.plan is not None and log.plan.status == 0 else np.inf
    inserted = log.t >= t_start - 1e-9
    # AV_LC
    jx = np.gradient(log.a[:, i], dt)
    jy = np.gradient(np.gradient(np.gradient(log.y_front[:, i], dt), dt), dt)
    speed_lc = log.v[:, i]
    obstacles = [j for j in range(len(log.ids)) if log.roles[j] == ROLE_OBSTACLE and x0[j] > x0[i]]
    first_obstacle = min(obstacles, key=lambda j: x0[j]) if obstacles else None
    gap_front = ahead[0] if ahead else None
    lead_x = np.where(
        inserted,
        log.x_front[:, gap_front] - log.length[gap_front],
        log.x_front[:, first_obstacle] - log.length[first_obstacle] if first_obstacle is not None else np.inf,
    )
    lead_v = np.where(inserted, log.v[:, gap_front], log.v[:, first_obstacle] if first_obstacle is not None else 0.0)
    lc_terms = weighted_terms(
        np.hypot(jx, jy),
        np.abs(speed_lc - av_desired_speed),
        safety_cost(speed_lc, lead_v, lead_x - log.x_front[:, i], costs),
        costs,
    )[window]
    # followers
    tf_terms, first_gap = [], None
    for rank, j in enumerate(followers):
        if rank == 0:
            ahead_x = np.where(
                inserted, log.x_front[:, i] - log.length[i], log.x_front[:, gap_front] - log.length[gap_front]
            )
            ahead_v = np.where(inserted, log.v[:, i], log.v[:, gap_front])
        else:
            prev = followers[rank - 1]
            ahead_x, ahead_v = log.x_front[:, prev] - log.length[prev], log.v[:, prev]
        if rank == 0:
            first_gap = ahead_x - log.x_front[:, j]
        tf_terms.append(
            weighted_terms(
                np.abs(log.jerk[:, j]),
                np.abs(log.v[:, j] - desired_speeds[int(log.ids[j])]),
                safety_cost(log.v[:, j], ahead_v, ahead_x - log.x_front[:, j], costs),
                costs,
            )[window]
        )
    tf = np.stack(tf_terms, axis=1)
    j_lc = float(lc_terms.sum() * dt)
    j_tf = float((tf.sum(axis=(0, 2)) * weights).sum() * dt)
    return RealisedCosts(
        j_lc=j_lc,
        j_tf=j_tf,
        follower_ids=log.ids[followers],
        per_step_lc=lc_terms,
        per_step_tf=tf,
        t=t,
        first_follower_gap=first_gap,
    )
