"""`paretolane bench rsu`'s flood case: a real rsu_planner node, flooded over DDS, then asked for real.

One rsu_planner process on a private loopback domain; this process publishes one traffic
state (bench.scenes.burst_state, five lane changers), then `flood` distinct requests as the attack
of issue 35 sent them (t0 = 900 000 s and on, one claimed vehicle per request, none in the
state), as fast as rclpy publishes, from a writer deep enough to keep them all; then, from
its own writer as a vehicle's would be (the planner's reader interleaves writers; one writer's
samples arrive in order), one legitimate request for the first lane changer planned OK here.
Printed: requests sent, answers received by status,
requests lost (sent, never answered: an answer the planner published that a reader lagging
more than the plan writer's depth behind the flood never got), the legitimate request's status and its latency from
its publication, and the planner's own count of what it refused (its exit line).
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

FLOOD_T0 = 900_000.0  # s: the attack's t0, far past any state
FLOOD_VEHICLE_BASE = 5000  # the claimed vehicles' ids (none is in the state)
DISCOVERY_TIMEOUT = 120.0  # s for the planner to start (its warm-up plan) and match
QUIET = 2.0  # s without a new answer after which the flood's answers are all in
LEGIT_TIMEOUT = 60.0  # s the legitimate request may take before it counts as unanswered
FEASIBLE_SEARCH = 5  # lane changers in the state, the first with an OK plan makes the real request


def _feasible_changer(config: dict, drivers: dict, state: bytes, changers: list[int], t0: float) -> int:
    """The first lane changer (front to back) whose request is planned OK in this process."""
    from rsu_planner.service import PlannerService
    from rsu_planner.settings import load_planner_settings, prediction_overrides

    from lc_msgs.msg import LaneChangePlan, LaneChangeRequest

    settings = load_planner_settings(overrides=prediction_overrides(drivers))
    for vehicle in changers:
        service = PlannerService(config, settings, None, lambda _: None)
        service.on_state(state)
        [answer] = service.on_request(LaneChangeRequest(request_id=1, vehicle_id=vehicle, target_lane=0, t0=t0))
        if answer.plan.status == LaneChangePlan.STATUS_OK:
            return vehicle
    return changers[0]


def flood_case(config: dict, drivers: dict, flood: int, domain_id: int | None) -> int:
    from paretolane.bench.scenes import burst_state
    from paretolane.graph.dds import graph_env
    from paretolane.graph.launch import GraphError, _executable
    from paretolane.graph.processes import ProcessGroup

    domain, env = graph_env(domain_id)  # DdsConfigError: cli.main reports it
    os.environ.update(env)  # this process's own participant: the same private loopback domain
    state, changers, t0 = burst_state(config, drivers, FEASIBLE_SEARCH)
    vehicle = _feasible_changer(config, drivers, state, changers, t0)
    print(f"flood: one rsu_planner node on ROS_DOMAIN_ID {domain}; {flood} requests, then one real", flush=True)
    try:
        planner = _executable("rsu_planner_node")
    except GraphError as error:
        print(f"paretolane bench rsu: {error}", file=sys.stderr)
        return 1
    folder = Path(tempfile.mkdtemp(prefix="paretolane-bench-flood-"))  # kept when something fails
    with ProcessGroup(env, folder) as group:
        process = group.start("rsu_planner", [planner])
        try:
            result = _flood(state, vehicle, t0, flood, lambda: process.popen.poll() is None)
        finally:
            group.stop()
        refused = [line for line in process.log_tail(40).splitlines() if "rejected messages" in line]
    if result is None:
        print(f"paretolane bench rsu: the planner did not start or match; its log:\n{process.log_tail()}")
        print(f"its logs kept in {folder}")
        return 1
    shutil.rmtree(folder)
    sent, statuses, legit_status, latency, send_time = result
    answered = sum(statuses.values())
    print(
        f"flood of {flood}: sent {sent} in {send_time:.2f} s; answered {answered} "
        f"({', '.join(f'{k} {v}' for k, v in sorted(statuses.items()))}); lost {sent - answered}; "
        f"the real request after it: {legit_status}"
        + (f" after {latency * 1e3:.0f} ms (target: within the burst's 2 s)" if latency is not None else ""),
        flush=True,
    )
    count = refused[-1].split("rejected messages: ", 1)[1] if refused else "not in its log"
    print(f"planner's own count of what it refused: {count}")
    return 0


def _flood(state: bytes, vehicle: int, t0: float, flood: int, alive):
    """(sent, statuses of the answers, the real one's status, its latency s, flood send time s), or None."""
    import rclpy
    from rclpy.serialization import deserialize_message

    from lc_msgs.msg import LaneChangePlan, LaneChangeRequest, TrafficState
    from lc_ros import qos

    names = {
        getattr(LaneChangePlan, n): n.removeprefix("STATUS_") for n in dir(LaneChangePlan) if n.startswith("STATUS_")
    }
    rclpy.init()
    try:
        node = rclpy.create_node("paretolane_bench_flood")
        state_pub = node.create_publisher(TrafficState, qos.TOPIC_STATE, qos.lockstep_qos())
        request_pub = node.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.reliable(flood, True))
        vehicle_pub = node.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.queue_qos())  # its own writer
        answers: dict[int, tuple[int, float]] = {}
        node.create_subscription(
            LaneChangePlan,
            qos.TOPIC_PLAN,
            lambda msg: answers.setdefault(msg.request_id, (msg.status, time.perf_counter())),
            qos.intake_qos(),
        )
        deadline = time.monotonic() + DISCOVERY_TIMEOUT
        publishers = (request_pub, vehicle_pub, state_pub)
        while any(p.get_subscription_count() < 1 for p in publishers) and alive():
            if time.monotonic() > deadline:
                return None
            rclpy.spin_once(node, timeout_sec=0.1)
        if not alive():
            return None
        time.sleep(0.5)  # let the match settle both ways
        state_pub.publish(deserialize_message(state, TrafficState))
        started = time.perf_counter()
        for k in range(flood):
            request_pub.publish(
                LaneChangeRequest(request_id=1 + k, vehicle_id=FLOOD_VEHICLE_BASE + k, target_lane=0, t0=FLOOD_T0 + k)
            )
        legit_id = flood + 1
        sent_at = time.perf_counter()
        vehicle_pub.publish(LaneChangeRequest(request_id=legit_id, vehicle_id=vehicle, target_lane=0, t0=t0))
        send_time = sent_at - started
        last, count = time.perf_counter(), 0
        while alive():
            rclpy.spin_once(node, timeout_sec=0.05)
            if len(answers) != count:
                last, count = time.perf_counter(), len(answers)
            waited = time.perf_counter() - last
            if (legit_id in answers and waited > QUIET) or time.perf_counter() - sent_at > LEGIT_TIMEOUT:
                break
        statuses = Counter(names.get(status, str(status)) for status, _ in answers.values())
        if legit_id in answers:
            status, at = answers[legit_id]
            return flood + 1, statuses, names.get(status, str(status)), at - sent_at, send_time
        return flood + 1, statuses, "never answered", None, send_time
    finally:
        rclpy.try_shutdown()
