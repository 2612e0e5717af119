"""`replay --check` of a work-zone recording: every plan, HELD answer and gap advice re-derived, and
the physical invariants over every vehicle.

The recording's `paretolane` metadata names the run (arm, seed, the work zone's and the drivers'
overrides: paretolane.graph.workzone_graph writes it). A fresh RSU in this process
(rsu_planner.in_process: the planner behind the merge coordinator, with the node's settings:
paretolane.config.workzone_rsu) is given the recorded messages in the lockstep's order — for each state, the
cancels stamped at it, then its batch of requests, then the state — and its answers and advice
must equal the recorded ones field by field (floats to rounding on another machine). Over the
recorded states: no two bodies touch (vehicle_sim.metrics.safety.collision_pairs: lateral
extents, so a car across the line counts against both lanes), no vehicle reverses or brakes
beyond `EMERGENCY_DECEL`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lc_ros import request_cdr, state_cdr

EMERGENCY_DECEL = 9.0  # m/s^2: the hardest braking a car can do (SUMO's emergencyDecel for every type here)
PLAN_FIELDS = (
    "status",
    "reason",
    "vehicle_id",
    "t0",
    "t_start",
    "t_end",
    "x_start",
    "y_start",
    "x_coeffs",
    "y_coeffs",
    "wait",
    "duration",
    "v_end",
    "distance",
    "j_lc",
    "j_tf",
    "selection",
    "evaluations",
)
ADVICE_FIELDS = ("changer_id", "vehicle_id", "status", "time_headway", "space_headway", "until", "max_decel")


def workzone_run_info(path: Path) -> dict | None:
    """The recording's work-zone run (arm, seed, overrides, driver_overrides), or None for another run."""
    from paretolane.recording.reader import open_reader
    from paretolane.recording.recorder import METADATA

    with path.open("rb") as stream:
        reader = open_reader(stream)
        try:
            records = list(reader.iter_metadata())
        except Exception:  # (a cut-off file's reader has no summary to list them from)
            return None
    for record in records:
        if record.name == METADATA and "workzone" in record.metadata:
            return json.loads(record.metadata["workzone"])
    return None


def _recorded(path: Path) -> dict[str, list]:
    from lc_ros import qos
    from paretolane.recording.reader import open_reader

    topics = {qos.TOPIC_STATE: [], qos.TOPIC_REQUEST: [], qos.TOPIC_PLAN: [], qos.TOPIC_ADVICE: []}
    with path.open("rb") as stream:
        reader = open_reader(stream)
        for _, channel, message in reader.iter_messages(topics=sorted(topics)):
            topics[channel.topic].append((message.sequence, message.data))
    # in the publisher's order (the recorder numbers each topic's messages as they come)
    return {topic: [data for _, data in sorted(items)] for topic, items in topics.items()}


def check_workzone(path: Path, rsu) -> tuple[bool, str]:
    """(passed, report) for the work-zone recording `path`, re-derived by `rsu` (a fresh
    rsu_planner.in_process.InProcessRsu with the recorded run's settings)."""
    from lc_msgs.msg import LaneChangePlan, MergeAdvice
    from lc_ros import qos
    from paretolane.recording.replay import Comparison

    recorded = _recorded(path)
    requests: dict[int, list] = {}
    for data in recorded[qos.TOPIC_REQUEST]:
        msg = request_cdr.request_from_cdr(data)
        requests.setdefault(state_cdr.header_stamp_ns(data), []).append(msg)
    answers, advice = {}, {}
    for data in recorded[qos.TOPIC_STATE]:
        stamp = state_cdr.header_stamp_ns(data)
        batch = requests.pop(stamp, [])
        for cancel in [m for m in batch if m.cancel]:
            answers |= {a.plan.request_id: a.plan for a in rsu.cancel(cancel)}
        asked = [m for m in batch if not m.cancel]
        if asked:
            got, more = rsu.exchange(asked, data)
            answers |= {a.plan.request_id: a.plan for a in got}
            advice |= {one.request_id: one.message() for one in more}
        else:
            rsu.state(data)
    comparison = Comparison()
    plans = [_decoded(data, LaneChangePlan) for data in recorded[qos.TOPIC_PLAN]]
    given = [_decoded(data, MergeAdvice) for data in recorded[qos.TOPIC_ADVICE]]
    _compare(comparison, "plan", plans, answers, PLAN_FIELDS)
    _compare(comparison, "advice", given, advice, ADVICE_FIELDS)
    lines = [comparison.verdict(f"{len(plans)} answers and {len(given)} gap advice")]
    physical = _invariants(path)
    lines.append(physical[1])
    return not comparison.problems and physical[0], "\n".join(lines)


def _decoded(data: bytes, message_class):
    from rclpy.serialization import deserialize_message

    return deserialize_message(data, message_class)


def _compare(comparison, what: str, recorded: list, derived: dict, names: tuple[str, ...]) -> None:
    for msg in recorded:
        mine = derived.pop(msg.request_id, None)
        if mine is None:
            comparison.problems.append(f"{what} for request {msg.request_id}: recorded, not derived")
            continue
        for name in names:
            theirs, ours = getattr(msg, name), getattr(mine, name)
            theirs = list(theirs) if not isinstance(theirs, (str, int, float)) else theirs
            ours = list(ours) if not isinstance(ours, (str, int, float)) else ours
            if not comparison.same(ours, theirs):
                comparison.problems.append(f"{what} for request {msg.request_id}: {name} {theirs!r}, derived {ours!r}")
    for request_id in derived:
        comparison.problems.append(f"{what} for request {request_id}: derived, never recorded")


def _invariants(path: Path) -> tuple[bool, str]:
    """No bodies touching, no vehicle reversing or braking beyond a car's emergency deceleration."""
    from vehicle_sim.metrics.safety import collision_pairs

    from paretolane.recording.runlog import read_run

    log = read_run(path)
    contacts = collision_pairs(log)
    hardest, slowest = float(np.nanmin(log.a)), float(np.nanmin(log.v))
    problems = []
    if contacts:
        t, follower, leader = contacts[0]
        problems.append(f"{len(contacts)} pairs touch (first: vehicle {follower} into {leader} at t = {t:.1f} s)")
    if hardest < -EMERGENCY_DECEL - 1e-6:
        problems.append(f"a vehicle brakes at {hardest:.2f} m/s^2, beyond {EMERGENCY_DECEL:g}")
    if slowest < 0.0:
        problems.append(f"a vehicle reverses ({slowest:.2f} m/s)")
    vehicles = int(np.isfinite(log.x_front).any(axis=0).sum())
    summary = (f"{vehicles} vehicles over {log.t[-1]:.1f} s: hardest braking {hardest:.2f} m/s^2, slowest "
               f"{slowest:.2f} m/s, {len(contacts)} touching pairs")  # fmt: skip
    return not problems, ("invariants hold: " if not problems else "invariants FAIL: " + "; ".join(problems) + "\n") + (
        summary
    )
