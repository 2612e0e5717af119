"""`paretolane replay FILE.mcap [--rate R] | --check`.

Replay republishes every recorded message (the CDR bytes as recorded) on its topic, paced
by the recorded sim time (publish_time) divided by --rate, so live tools and nodes can
consume a log. --check needs no ROS graph: it re-runs the planner core on the recorded
request and traffic state and requires the recorded plan to be reproduced exactly (a
receding-horizon log: every replan, through the planner's own service; a log from another
machine: every float to ROUNDING, said so), and checks invariants over the whole log.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from rsu_planner.evaluation import predicted_braking
from rsu_planner.plan_message import SELECTIONS, plan_messages
from rsu_planner.planner import plan
from rsu_planner.state import planning_state
from vehicle_sim.metrics.safety import collision_pairs, guard_summary, run_safety, safety_line, vehicle_thresholds
from vehicle_sim.scenario import ROLE_AV, ROLE_HV, scene_from_state

from lc_ros import messages, qos
from paretolane.recording.runlog import read_run
from paretolane.recording.signatures import check_signatures

STATES_KEPT = 1000  # first traffic states kept while looking for the request's t0
ROUNDING = 1e-9  # relative: a float this close to the recorded one is another CPU's rounding, not a change


class Comparison:
    """Replanned against recorded, field by field: the differences in words, and whether any
    float matched only to rounding (a log recorded on another machine: compiled kernels round
    differently there; on the recording machine everything is equal bit for bit)."""

    def __init__(self):
        self.problems: list[str] = []
        self.rounded = False
        self.predicted_braking: dict[int, float] = {}  # follower id -> the plan's predicted min acceleration
        self.unanswered = 0  # requests made after the RSU went silent (the watchdog's event): no answer to compare

    def same(self, mine, theirs) -> bool:
        if isinstance(mine, (list, tuple)) or isinstance(theirs, (list, tuple)):
            return len(mine) == len(theirs) and all(self.same(a, b) for a, b in zip(mine, theirs, strict=True))
        if mine == theirs:
            return True
        if (
            isinstance(mine, float)
            and isinstance(theirs, float)
            and abs(mine - theirs) <= ROUNDING * max(abs(mine), abs(theirs), 1e-3)
        ):
            self.rounded = True
            return True
        return False

    def verdict(self, what: str) -> str:
        if self.problems:
            return f"{what} NOT reproduced:\n  " + "\n  ".join(self.problems[:20])
        if self.unanswered:
            what += f" ({self.unanswered} later requests unanswered: the RSU went silent)"
        if self.rounded:
            return f"{what} reproduced to rounding (floats within {ROUNDING:g} relative: another machine's arithmetic)"
        return f"{what} reproduced exactly"


SELECTION_NAMES = {code: name for name, code in SELECTIONS.items()}  # LaneChangePlan.selection
PLAN_FIELDS = ("t_start", "t_end", "wait", "duration", "v_end", "distance", "j_lc", "j_tf", "evaluations")


def _decoded(path: Path, topics: set[str]):
    from mcap_ros2.decoder import DecoderFactory

    from paretolane.recording.reader import open_reader

    with path.open("rb") as stream:
        reader = open_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=sorted(topics)):
            yield channel.topic, message, decoded


def reproduce_plan(path: Path, inputs) -> Comparison | list[str]:
    """Re-plan from the recorded request and state; differences from the recorded plan, in words."""
    request = recorded_plan = None
    states = {}
    for topic, _, decoded in _decoded(path, {qos.TOPIC_REQUEST, qos.TOPIC_PLAN, qos.TOPIC_STATE}):
        if topic == qos.TOPIC_REQUEST and request is None:
            request = decoded
        elif topic == qos.TOPIC_PLAN and recorded_plan is None:
            recorded_plan = decoded
        elif topic == qos.TOPIC_STATE and len(states) < STATES_KEPT:  # the state at t0 precedes the request
            states[messages.ns_from_stamp(decoded.header.stamp)] = decoded
    if request is None or recorded_plan is None:
        return ["the log has no lane-change request and plan"]
    t_ns = messages.ns_from_seconds(request.t0)
    if t_ns not in states:
        return [f"no recorded traffic state at the request's t0 = {request.t0:.2f} s"]
    scene = scene_from_state(
        messages.vehicles_from_msg(states[t_ns]),
        request.vehicle_id,
        request.target_lane,
        inputs.drivers,
        inputs.scenario["lane_change"]["stage1_leader"],
        inputs.planner["selection_radius"],
    )
    settings = {
        **inputs.planner,
        "selection": {
            **inputs.planner["selection"],
            "rule": SELECTION_NAMES[recorded_plan.selection],
            "weight": recorded_plan.selection_weight,
        },
    }
    state = planning_state(scene, inputs.scenario, settings)
    result = plan(state, settings)
    replanned, _ = plan_messages(result, state, request.vehicle_id, t_ns)
    check = Comparison()
    if result.selected is not None:
        check.predicted_braking = predicted_braking(state, result.selected.decisions)
    if replanned.status != recorded_plan.status:
        check.problems.append(f"status: recorded {recorded_plan.status}, replanned {replanned.status}")
    for name in PLAN_FIELDS:
        if not check.same(getattr(replanned, name), getattr(recorded_plan, name)):
            check.problems.append(
                f"plan.{name}: recorded {getattr(recorded_plan, name)!r}, replanned {getattr(replanned, name)!r}"
            )
    for name in ("x_coeffs", "y_coeffs"):
        if not check.same(list(getattr(replanned, name)), list(getattr(recorded_plan, name))):
            check.problems.append(f"plan.{name} differ")
    return check


RECEDING_FIELDS = ("status", "revision", "action", "t0", "t_start", "t_end", "v_end", "effective_time")


def recorded_requests(path: Path) -> list:
    """The recorded lane-change requests, in order."""
    return [d for _, _, d in _decoded(path, {qos.TOPIC_REQUEST})]


def replans_of(requests: list) -> list:
    """The replan requests among `requests` (a receding-horizon run's; older logs have no field)."""
    return [r for r in requests if getattr(r, "replan", False)]


def reproduce_through_service(path: Path, inputs, requests: list) -> list[str]:
    """A log with replans (receding horizon) or with several vehicles' requests: the recorded
    traffic states and requests fed, in recorded order, to a PlannerService (with the run's
    replan interval and latency, from its requests; plan once without replans), so every
    vehicle's plan is made in the world the earlier ones committed; every answer must equal
    the recorded one (status, revision, action, times, quintics; a plan-once answer every
    field `reproduce_plan` compares too)."""
    from rsu_planner.service import PlannerService

    replans = replans_of(requests)
    if replans:
        interval = replans[1].t0 - replans[0].t0 if len(replans) > 1 else inputs.scenario["dt"]
        replan = {**inputs.planner["replan"], "interval": interval, "latency": replans[0].latency}
    else:
        replan = {**inputs.planner["replan"], "interval": 0.0}
    fields = RECEDING_FIELDS if replans else RECEDING_FIELDS + PLAN_FIELDS
    recorded, first = {}, None
    for _topic, _, decoded in _decoded(path, {qos.TOPIC_PLAN}):
        recorded[decoded.request_id] = decoded
        first = decoded if first is None else first
    selection = {**inputs.planner["selection"], "rule": SELECTION_NAMES[first.selection]}
    if not replans:
        selection["weight"] = first.selection_weight
    settings = {**inputs.planner, "replan": replan, "selection": selection}
    warnings: list[str] = []
    service = PlannerService(inputs.scenario, settings, None, warnings.append)
    answers = []
    from mcap_ros2.decoder import DecoderFactory

    from paretolane.recording.reader import open_reader

    with path.open("rb") as stream:
        reader = open_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=[qos.TOPIC_STATE, qos.TOPIC_REQUEST]):
            if channel.topic == qos.TOPIC_STATE:
                answers += service.on_state(message.data)
            else:
                answers += service.on_request(decoded)
    check = Comparison()
    silent = any("the RSU is silent" in e.text for _, _, e in _decoded(path, {qos.TOPIC_EVENTS}))
    unanswered = 0
    for answer in answers:
        mine, theirs = answer.plan, recorded.get(answer.plan.request_id)
        if theirs is None and silent and mine.t0 >= max(p.t0 for p in recorded.values()):
            unanswered += 1  # asked after the RSU went silent (the simulator's watchdog): never answered
            continue
        if theirs is None:
            check.problems.append(f"request {mine.request_id}: no recorded answer")
            continue
        for name in fields:
            if not check.same(getattr(mine, name), getattr(theirs, name)):
                was, now = getattr(theirs, name), getattr(mine, name)
                check.problems.append(f"request {mine.request_id} {name}: recorded {was!r}, replanned {now!r}")
        if not (
            check.same(list(mine.x_coeffs), list(theirs.x_coeffs))
            and check.same(list(mine.y_coeffs), list(theirs.y_coeffs))
        ):
            check.problems.append(f"request {mine.request_id}: quintics differ")
    if len(answers) - unanswered != len(recorded):
        check.problems.append(f"{len(recorded)} plans recorded, {len(answers)} replanned")
    check.unanswered = unanswered
    return check


def invariants(log, inputs) -> list[str]:
    """Times monotonic at dt, no collision in any lane, AV_LC's motion within the planner's limits."""
    problems = []
    dt = inputs.scenario["dt"]
    steps = np.diff(np.rint(log.t * 1e9).astype(np.int64))
    if not np.all(steps == round(dt * 1e9)):
        problems.append(f"sim time not monotonic at dt = {dt} s (steps {sorted(set(steps.tolist()))[:4]} ns)")
    for t, behind, ahead in collision_pairs(log):
        problems.append(f"collision at t = {t:.1f} s: vehicle {behind} into {ahead}")
    _, emergency = vehicle_thresholds(log, inputs.drivers)
    modelled = np.isin(log.roles, (ROLE_HV, ROLE_AV))
    beyond = modelled[None, :] & (log.a < -emergency[None, :] - 1e-9)
    for k, j in zip(*np.nonzero(beyond), strict=True):
        problems.append(
            f"vehicle {log.ids[j]} braked at {log.a[k, j]:.2f} m/s^2 at t = {log.t[k]:.1f} s, beyond its "
            f"emergency_decel {emergency[j]:g} m/s^2"
        )
    limits = inputs.planner["constraints"]
    lane_changes = {0: log.plan}  # AV_LC's (first) plan, and every further lane changer's first OK plan
    for answer in log.plans:
        if answer.status == 0 and answer.vehicle_id != 0:
            lane_changes.setdefault(answer.vehicle_id, answer)
    # the plan's limits bind the plan's commands: where the onboard safety layer overrode one (it
    # brakes up to the emergency deceleration, at once), and the step after, they do not
    guarded = {(round(e.t * 1e9), e.vehicle_id) for e in log.guard}
    for vehicle, answer in lane_changes.items():
        if answer is None or answer.status != 0:
            continue
        name, i = "AV_LC" if vehicle == 0 else f"vehicle {vehicle}", log.column(vehicle)
        if log.t[-1] < answer.t_end - 0.5 * dt:  # a node died, or the recorder was stopped early
            problems.append(
                f"the log ends at t = {log.t[-1]:.1f} s, before {name}'s lane change ends (t_end {answer.t_end:.1f} s)"
            )
        during = (log.t >= answer.t_start) & (log.t <= answer.t_end)
        speed = log.v[during, i]
        if speed.size and (speed.min() < limits["v_min"] - 1e-6 or speed.max() > limits["v_max"] + 1e-6):
            problems.append(f"{name} speed {speed.min():.2f}..{speed.max():.2f} m/s outside the limits")
        overridden = np.array([(round((t - dt) * 1e9), vehicle) in guarded for t in log.t])  # a: the step before's
        if np.any((np.abs(log.a[during, i]) > limits["a_max"] + 1e-6) & ~overridden[during]):
            problems.append(f"{name} acceleration over a_max")
    for vehicle in sorted({c[3] for c in log.commands}):  # each lane changer's commands in turn
        own = [c for c in log.commands if c[3] == vehicle]
        accel = np.array([c[1] for c in own])
        near_guard = np.array([any((round((c[0] + d) * 1e9), vehicle) in guarded for d in (0.0, -dt)) for c in own])
        if np.any((np.abs(np.diff(accel)) > limits["j_max"] * dt + 1e-9) & ~near_guard[1:]):
            problems.append(f"commanded jerk over j_max (vehicle {vehicle})")
    if any(-e.applied > emergency.max() + 1e-9 for e in log.guard):
        problems.append("the onboard safety layer braked beyond the emergency deceleration")
    return list(dict.fromkeys(problems))[:20]


def replay(path: Path, rate: float) -> int:
    import rclpy
    from lc_ros.state_cdr import with_empty_auth

    from paretolane.recording.reader import open_reader
    from paretolane.recording.recorder import TOPICS, _message_class, recorded_before_auth

    rclpy.init()
    node = rclpy.create_node("paretolane_replay")
    publishers = {}
    with path.open("rb") as stream:
        reader = open_reader(stream)
        for topic, (type_name, profile, _) in TOPICS.items():  # every project topic (a cut-off file has no summary)
            publishers[topic] = node.create_publisher(_message_class(type_name), topic, profile())
        time.sleep(1.0)  # let subscribers discover the publishers
        first_sim = first_wall = None
        count, upgrade = 0, {}  # schema id -> recorded before its kind had an auth
        try:
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                if first_sim is None:
                    first_sim, first_wall = message.publish_time, time.monotonic()
                due = first_wall + (message.publish_time - first_sim) / 1e9 / rate
                while time.monotonic() < due:
                    rclpy.spin_once(node, timeout_sec=min(0.01, max(due - time.monotonic(), 0.0)))
                if channel.topic in publishers:  # serialized bytes, as recorded
                    if schema.id not in upgrade:
                        upgrade[schema.id] = recorded_before_auth(schema.data, schema.name)
                    publishers[channel.topic].publish(
                        with_empty_auth(message.data) if upgrade[schema.id] else message.data
                    )
                count += 1
        except KeyboardInterrupt:
            pass
    print(f"replayed {count} messages from {path}")
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def check_run(path: Path, inputs, keys: Path | None = None) -> int:
    """`replay --check`: with `keys`, every signature checked (a message whose signature fails
    is a problem: the reproduction below would read it as the run's); every plan of the run
    reproduced from its recorded inputs, the invariants over every step, the safety figures
    printed; 0 when all hold."""
    signatures = None
    if keys is not None:
        signatures = check_signatures(path, keys)
        print(f"{signatures.line()} (keys {keys})")
    log = read_run(path)
    if log.engine and log.engine != inputs.scenario["backend"]:  # re-plan in the world the run had
        print(f"traffic engine: {log.engine} (the recording's), not the scenario's {inputs.scenario['backend']}")
        inputs = replace(inputs, scenario={**inputs.scenario, "backend": log.engine})
    requests = recorded_requests(path)
    replans = replans_of(requests)
    vehicles = {r.vehicle_id for r in requests}
    if replans or len(vehicles) > 1:
        check = reproduce_through_service(path, inputs, requests)
        what = f"{len(log.plans)} plans" + (
            f" (receding horizon, {len(replans)} replans)" if replans else f" of {len(vehicles)} vehicles"
        )
    else:
        check, what = reproduce_plan(path, inputs), "plan"
    print(check.verdict(what))
    broken = invariants(log, inputs)
    if log.truncated:
        broken.insert(0, "the recording was cut off (no summary: its recorder was killed or could not write); "
                         f"read up to its last whole chunk ({log.t[-1]:.1f} s); `paretolane record --recover` "
                         "writes the readable part as a closed file")  # fmt: skip
    print(f"invariants over {len(log.t)} steps: " + ("all hold" if not broken else "\n  " + "\n  ".join(broken)))
    t0 = log.plan.t0 if log.plan is not None else log.t[0]
    safety = run_safety(log, inputs.drivers, t0)
    print(f"safety from t0 = {t0:.1f} s: {safety_line(safety)}")
    print(f"onboard safety layer: {guard_summary(log)}")
    for _, _, event in _decoded(path, {qos.TOPIC_EVENTS}):  # what the vehicle did on its own (watchdog)
        print(f"vehicle {event.vehicle_id} on its own: {event.text}")
    predicted = getattr(check, "predicted_braking", {})
    for vehicle, figures in safety["followers"].items():
        planned = f" (predicted {predicted[vehicle]:.2f})" if vehicle in predicted else ""
        print(
            f"  follower {vehicle}: min acceleration {figures['min_accel_m_s2']:.2f} m/s^2{planned}, "
            f"max |jerk| {figures['max_abs_jerk_m_s3']:.1f} m/s^3"
        )
    for text in safety["events"]:
        print(f"  {text}")
    forged = signatures is not None and signatures.rejected > 0
    if forged:
        print(f"{signatures.rejected} recorded messages fail their signature: forged or changed")
    return 0 if not check.problems and not broken and not forged else 1
