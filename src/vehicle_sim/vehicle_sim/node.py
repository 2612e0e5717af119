"""vehicle_sim node: owns time, steps the traffic in lockstep with the planner and tracker.

Each step publishes /clock and /traffic/state. At t0 it publishes the lane-change request
and waits for /rsu/plan; from t_start it waits, every step, for the /av_lc/control command
answering that step's state and drives AV_LC with it through the bicycle model. A missing
input ends the run after `step_timeout` with an error naming it (exit status 3). The
stepping itself is vehicle_sim.run.SceneSimulator, the same as every offline run.
"""

from __future__ import annotations

import json
import math
import secrets
import sys
import time
from pathlib import Path

import numpy as np

from vehicle_sim import messages, qos, validation
from vehicle_sim.config_io import EXIT_BAD_INPUT, ConfigError, Field
from vehicle_sim.parameters import AV
from vehicle_sim.rejections import Rejections
from vehicle_sim.ros_shell import declare_parameters, scenario_and_drivers
from vehicle_sim.run import SceneSimulator
from vehicle_sim.scenario import (
    ORIGIN_LANE,
    ROLE_AV,
    ROLE_HV,
    TARGET_LANE,
    TargetLaneWarmup,
    WarmupError,
    build_scene,
)
from vehicle_sim.wall_clock import PUBLISHING, STEPPING, WAITING_FOR_COMMAND, WAITING_FOR_PLAN, PhaseTimer

EXIT_MISSING_INPUT = 3
REQUEST_PREFIX_BITS, REQUEST_COUNTER_BITS = 47, 16  # request id = random run prefix, then a counter
MAX_COMMANDS_WAITING = 1000  # commands kept for steps not yet reached; more are rejected
ACK_TIMEOUT = 5.0  # s to wait at exit for subscribers to acknowledge the last messages
# the node's own ROS parameters; their values are in config/vehicle_sim_node.yaml
NODE_PARAMETERS = {
    "expected_subscribers": Field(
        int, 0, "", "wait for this many /traffic/state subscribers before publishing", 0, 100
    ),
    "startup_timeout": Field(float, 30.0, "s", "time to wait for those subscribers", 0.0, 600.0),
    "step_timeout": Field(float, 20.0, "s", "time to wait for a step's input (plan, command)", 0.1, 600.0),
    "tail": Field(float, 10.0, "s", "time simulated after t_end", 0.0, 600.0),
    "infeasible_hold": Field(float, 30.0, "s", "time simulated after t0 while no plan is feasible", 0.0, 600.0),
    "replan_interval": Field(float, 1.0, "s", "time between requests while no plan is feasible", 0.1, 60.0),
    "wheelbase": Field(float, 2.8, "m", "AV_LC's wheelbase in the bicycle model (the plant)", 0.5, 10.0),
    "publish_lead": Field(
        float, 0.0, "s", "time before t0 from which the warming-up target lane is published", 0.0, 3600.0
    ),
    "timing_file": Field(str, "", "", "write the real-time factor and wall time per phase here as JSON ('' = none)"),
}


class MissingInputError(RuntimeError):
    pass


def main(argv: list[str] | None = None) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Header
    from visualization_msgs.msg import MarkerArray

    from lc_msgs.msg import ControlCommand, LaneChangePlan, LaneChangeRequest, TrafficState
    from vehicle_sim import bicycle
    from vehicle_sim.lean_executor import LeanExecutor

    rclpy.init(args=argv)
    node = Node("vehicle_sim")
    log = node.get_logger()
    try:
        p = declare_parameters(node, NODE_PARAMETERS, "vehicle_sim", "vehicle_sim_node.yaml")
        config, drivers = scenario_and_drivers(node)
        warm = TargetLaneWarmup(config, drivers)
        lead_steps = min(round(p["publish_lead"] / config["dt"]), warm.steps)
        while warm.k < warm.steps - lead_steps:  # the warm-up at full speed, unpublished
            warm.advance()
    except (ConfigError, WarmupError) as error:
        log.error(str(error))
        node.destroy_node()
        rclpy.try_shutdown()
        return EXIT_BAD_INPUT
    dt_ns = messages.ns_from_seconds(config["dt"])
    t0_ns = messages.ns_from_seconds(warm.steps * config["dt"])
    scene = sim = None  # built at t0, when AV_LC and the stopped vehicles enter
    i = -1
    lane_width = config["lane_change"]["lane_width"]

    clock_pub = node.create_publisher(Clock, qos.TOPIC_CLOCK, qos.lockstep_qos())
    state_pub = node.create_publisher(TrafficState, qos.TOPIC_STATE, qos.lockstep_qos())
    request_pub = node.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.latched_qos())
    markers_pub = node.create_publisher(MarkerArray, qos.TOPIC_MARKERS, qos.lockstep_qos())
    # the answer to the outstanding request only; commands by stamp, from the current step on
    inbox: dict = {"plan": None, "request_id": None, "commands": {}, "now_ns": 0}
    vehicle_markers = messages.VehicleMarkers()
    rejections = Rejections(log.warning)
    run_prefix = secrets.randbits(REQUEST_PREFIX_BITS) << REQUEST_COUNTER_BITS  # unique across runs
    requests_made = 0

    def on_plan(msg) -> None:
        problem = validation.plan_problem(msg)
        if problem is not None:
            rejections.reject(f"plan: {problem[0]}", problem[1])
        elif msg.request_id != inbox["request_id"]:
            rejections.reject("plan for another request", f"request {msg.request_id}")
        elif scene is None or msg.vehicle_id != scene.ids[i]:
            rejections.reject("plan for another vehicle", f"vehicle {msg.vehicle_id}")
        else:
            inbox["plan"] = msg

    def on_command(msg) -> None:
        problem = validation.command_problem(msg)
        t_ns = messages.ns_from_stamp(msg.header.stamp)
        if problem is not None:
            rejections.reject(f"command: {problem[0]}", problem[1])
        elif scene is None or msg.vehicle_id != scene.ids[i]:
            rejections.reject("command for another vehicle", f"vehicle {msg.vehicle_id}")
        elif t_ns < inbox["now_ns"] or len(inbox["commands"]) >= MAX_COMMANDS_WAITING:
            rejections.reject("command for a past or far step", f"stamp {t_ns} ns")
        else:
            inbox["commands"][t_ns] = msg

    node.create_subscription(LaneChangePlan, qos.TOPIC_PLAN, on_plan, qos.plan_reader_qos())
    node.create_subscription(ControlCommand, qos.TOPIC_CONTROL, on_command, qos.lockstep_qos())

    executor = LeanExecutor(context=node.context)  # one for the run, its wait set reused (lean_executor)
    executor.add_node(node)

    def wait_for(what: str, ready, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not ready():
            if time.monotonic() > deadline:
                raise MissingInputError(f"no {what} within {timeout:g} s")
            executor.spin_once(timeout_sec=0.01)

    def publish(t_ns: int, *vehicles) -> None:
        """/traffic/state, /clock and the markers for one step; `vehicles` as state_columns takes them.

        The state goes first and as CDR bytes written by numpy: the tracker answers it while
        the rest is published.
        """
        columns = messages.state_columns(*vehicles)
        state_pub.publish(messages.traffic_state_cdr(t_ns, columns))
        clock_pub.publish(Clock(clock=messages.stamp(t_ns)))
        markers_pub.publish(vehicle_markers(t_ns, columns))

    def publish_scene(t_ns: int, y_lc: float, heading_lc: float) -> None:
        s = sim.state
        lanes = scene.lanes.copy()
        lanes[i] = TARGET_LANE if abs(y_lc) > lane_width / 2 else ORIGIN_LANE
        y = np.where(scene.lanes == TARGET_LANE, lane_width, 0.0)
        y[i] = y_lc
        heading = np.zeros_like(s.x)
        heading[i] = heading_lc
        size = scene.params
        publish(t_ns, scene.ids, lanes, scene.roles, s.x, y, heading, s.v, s.a, s.jerk, size.length, size.width)

    # before t0 only the target lane exists: AV_LC and the stopped vehicles enter at t0
    n_target = warm.state.x.shape[0]
    target_lane = (
        np.arange(1, n_target + 1),
        np.full(n_target, TARGET_LANE),
        np.where(np.array(warm.classes) == AV, ROLE_AV, ROLE_HV),
    )
    target_y, target_heading = np.full(n_target, lane_width), np.zeros(n_target)

    def publish_target_lane(t_ns: int) -> None:
        w = warm.state
        publish(
            t_ns, *target_lane, w.x, target_y, target_heading, w.v, w.a, w.jerk, warm.params.length, warm.params.width
        )

    status = 0
    phases = PhaseTimer()  # where the wall time goes; restarted once the subscribers are there
    steps = 0
    try:
        wait_for(
            f"{p['expected_subscribers']} subscriber(s) on {qos.TOPIC_STATE}",
            lambda: (
                state_pub.get_subscription_count() >= p["expected_subscribers"]
                and (p["expected_subscribers"] == 0 or request_pub.get_subscription_count() >= 1)
            ),
            p["startup_timeout"],
        )
        phases.restart()  # the real-time factor counts from publishing start
        while not warm.done:  # the published end of the warm-up, stamped back from t0 in whole steps
            publish_target_lane(t0_ns - (warm.steps - warm.k) * dt_ns)
            phases.lap(PUBLISHING)
            warm.advance()
            steps += 1
            executor.spin_once(timeout_sec=0.0)
            phases.lap(STEPPING)
        scene = build_scene(config, drivers, warm.finish())
        log.info(scene.warmup.summary())
        sim = SceneSimulator(scene, config)
        i = scene.av_lc
        next_request_ns = t0_ns
        stop_ns = t0_ns + messages.ns_from_seconds(p["infeasible_hold"])
        vehicle = None  # AV_LC's bicycle state (front bumper x, y, heading, speed) in stage 2
        while True:
            t_ns = t0_ns + sim.steps_done * dt_ns
            y_lc, heading_lc = (vehicle[1], vehicle[2]) if vehicle is not None else (0.0, 0.0)
            publish_scene(t_ns, y_lc, heading_lc)
            phases.lap(PUBLISHING)
            inbox["now_ns"] = t_ns
            if sim.t_start is None and t_ns >= next_request_ns:
                requests_made += 1
                inbox.update(plan=None, request_id=run_prefix + requests_made)
                request_pub.publish(
                    LaneChangeRequest(
                        header=Header(stamp=messages.stamp(t_ns)),
                        request_id=inbox["request_id"],
                        vehicle_id=int(scene.ids[i]),
                        target_lane=TARGET_LANE,
                        t0=messages.seconds_from_ns(t_ns),
                    )
                )
                phases.lap(PUBLISHING)
                wait_for(
                    f"plan on {qos.TOPIC_PLAN} for request {inbox['request_id']} at t0 = {t_ns / 1e9:.2f} s",
                    lambda: inbox["plan"] is not None,
                    p["step_timeout"],
                )
                phases.lap(WAITING_FOR_PLAN)
                plan = inbox["plan"]
                if plan.status == validation.PLAN_STATUS_OK:
                    sim.schedule_lane_change(plan.t_start)
                    stop_ns = messages.ns_from_seconds(plan.t_end + p["tail"])
                    log.info(
                        f"plan: t_start {plan.t_start:.1f} s, t_end {plan.t_end:.1f} s, v_end {plan.v_end:.1f} m/s"
                    )
                else:
                    next_request_ns = t_ns + messages.ns_from_seconds(p["replan_interval"])
                    log.warning(f"no feasible plan at t = {t_ns / 1e9:.1f} s: {plan.reason}; AV_LC keeps its lane")
            if t_ns >= stop_ns:
                break
            av_lc = None
            if sim.in_stage2(messages.seconds_from_ns(t_ns)):
                if vehicle is None:
                    vehicle = np.array([sim.state.x[i], 0.0, 0.0, sim.state.v[i]])
                wait_for(
                    f"control command on {qos.TOPIC_CONTROL} for t = {t_ns / 1e9:.2f} s",
                    lambda want=t_ns: want in inbox["commands"],
                    p["step_timeout"],
                )
                phases.lap(WAITING_FOR_COMMAND)
                command = inbox["commands"].pop(t_ns)
                for stale in [stamp for stamp in inbox["commands"] if stamp < t_ns]:
                    del inbox["commands"][stale]
                vehicle = bicycle.step(
                    vehicle, command.acceleration, command.steering_angle, p["wheelbase"], config["dt"]
                )
                av_lc = (vehicle[0], vehicle[1], vehicle[3] * math.cos(vehicle[2]), command.acceleration)
            sim.advance(av_lc)
            steps += 1
            if av_lc is None:  # a step that waited for its command has spun while it waited
                executor.spin_once(timeout_sec=0.0)
            phases.lap(STEPPING)
    except MissingInputError as error:
        log.error(f"lockstep stopped: {error}")
        status = EXIT_MISSING_INPUT
    except WarmupError as error:
        log.error(str(error))
        status = EXIT_BAD_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):  # SIGINT from whoever started us
        log.info("interrupted")
        status = 130
    wall = phases.elapsed()
    if node.context.ok():
        # reliable delivery of the last messages before exiting: recorders must not miss them
        from rclpy.duration import Duration

        for publisher in (state_pub, clock_pub, request_pub):
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))
    simulated = steps * config["dt"]
    factor = simulated / max(wall, 1e-9)
    collisions = sim.collisions if sim is not None else []  # None: stopped before t0
    braking = sim.braking.events if sim is not None else []
    log.info(
        f"simulated {simulated:.1f} s in {wall:.2f} s wall: real-time factor {factor:.1f}; "
        f"collisions: {len(collisions)}; braking events: {len(braking)}"
    )
    log.info(f"wall time by phase: {phases.summary()}")
    if p["timing_file"]:
        timing = {"status": status, "simulated_s": simulated, "wall_s": wall, "real_time_factor": factor}
        Path(p["timing_file"]).write_text(json.dumps(timing | phases.as_dict(), indent=2))
    for event in collisions:
        log.error(f"collision at t = {event.t:.1f} s: vehicle {event.follower_id} into {event.leader_id}")
    for event in braking:
        log.warning(event.describe())
    if rejections.total:
        log.warning(f"rejected messages: {rejections.summary()}")
    node.destroy_node()
    rclpy.try_shutdown()
    return status


if __name__ == "__main__":
    sys.exit(main())
