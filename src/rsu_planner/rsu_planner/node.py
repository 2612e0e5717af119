"""rsu_planner node: plans when asked, from the traffic state at the request's t0.

Subscribes /traffic/state and /rsu/lane_change_request; validates the state; runs the
planner core; publishes /rsu/plan and /rsu/pareto_front (transient-local: late joiners
get the last ones) and a nav_msgs/Path of the plan for visualisation. A bad or
unplannable state is answered with a plan of status INVALID_INPUT or INFEASIBLE and the
reason; the node never goes down over a message.
"""

from __future__ import annotations

import sys
import traceback

import numpy as np
from vehicle_sim.config_io import EXIT_BAD_INPUT, ConfigError, Field
from vehicle_sim.rejections import Rejections, kind_of
from vehicle_sim.ros_shell import declare_parameters, overrides, scenario_and_drivers, spin_until_stopped
from vehicle_sim.scenario import SceneInputError

from rsu_planner.parallel import MAX_PROCESSES, SplitEvaluator
from rsu_planner.planner import STATUS_OK, plan
from rsu_planner.quintic import evaluate as polyval
from rsu_planner.settings import DECISION_NAMES, load_planner_settings
from rsu_planner.state import planning_state
from vehicle_sim import kernels, messages, qos, state_cdr, validation

STATE_MEMORY = 200  # recent traffic states kept for a request that arrives after its state
MAX_PENDING = 100  # requests waiting for their state; one more is answered INVALID_INPUT
SELECTIONS = {"min_norm": 0, "leftmost": 1, "weighted_sum": 2}
# the node's own ROS parameters; their values are in config/rsu_planner_node.yaml
NODE_PARAMETERS = {
    "planner_file": Field(str, "", "", "planner settings YAML ('' = the shipped planner.yaml)"),
    "selection_rule": Field(
        str,
        "",
        "",
        "the front point published: min_norm, leftmost or weighted_sum ('' = the file's)",
        choices=("", *SELECTIONS),
    ),
    "evaluation_processes": Field(
        int, 2, "", "processes that share each population's evaluation (1 = this one only)", 1, MAX_PROCESSES
    ),
    "warm_up_plan": Field(bool, True, "", "plan once on the configured scenario at start, unpublished"),
}


def warm_up_plan(config: dict, drivers: dict, settings: dict, evaluator: SplitEvaluator, log) -> None:
    """One plan on the node's own scenario at start, published nowhere.

    A process's first plan pays for lazy imports, first calls into compiled code and fresh
    memory (here 0.32-0.38 s against 0.22-0.29 s for the next ones, 2026-12-12); after this
    the first request is planned at the speed of every later one. A scenario this cannot
    build is only logged: requests carry their own state.
    """
    from vehicle_sim.scenario import WarmupError, build_scene

    try:
        result = plan(planning_state(build_scene(config, drivers), config, settings), settings, evaluator=evaluator)
    except (ConfigError, WarmupError, SceneInputError, ValueError) as error:
        log.warning(f"warm-up plan skipped: {error}")
        return
    log.info(f"warm-up plan: {result.wall_time:.2f} s, {result.evaluations} evaluations")


def plan_messages(result, state, vehicle_id: int, stamp_ns: int, request_id: int = 0):
    """(LaneChangePlan, ParetoFront) from a PlanResult, answering request `request_id`."""
    from lc_msgs.msg import LaneChangePlan, ParetoFront

    msg = LaneChangePlan()
    msg.header.stamp = messages.stamp(stamp_ns)
    msg.request_id = request_id
    msg.vehicle_id = vehicle_id
    msg.t0 = state.t0
    msg.selection = SELECTIONS[result.rule]
    msg.selection_weight = float(result.weight)
    msg.planner_wall_time = float(result.wall_time)
    msg.evaluations = int(result.evaluations)
    msg.reason = result.reason
    front = ParetoFront()
    front.header.stamp = msg.header.stamp
    front.request_id = request_id
    front.vehicle_id = vehicle_id
    front.selected_index, front.baseline_index = result.selected_index, result.baseline_index
    if result.selected is None:
        msg.status = LaneChangePlan.STATUS_INFEASIBLE
        return msg, front
    from rsu_planner.trajectory import lane_change_motion

    chosen, k = result.selected, result.selected_index  # the selected plan is row k of the front
    motion = lane_change_motion(state, result.front_decisions)
    msg.status = LaneChangePlan.STATUS_OK
    msg.wait, msg.duration, msg.v_end, msg.distance = (float(v) for v in (*chosen.decisions[:3], motion.distance[k]))
    msg.t_start = state.t0 + msg.wait
    msg.t_end = msg.t_start + msg.duration
    msg.x_start, msg.y_start = float(motion.x_start[k]), 0.0
    msg.x_coeffs = [float(c) for c in motion.x_coeffs[k]]
    msg.y_coeffs = [float(c) for c in motion.y_coeffs[k]]
    msg.j_lc, msg.j_tf = float(chosen.j_lc), float(chosen.j_tf)
    front.j_lc = result.front_objectives[:, 0].tolist()
    front.j_tf = result.front_objectives[:, 1].tolist()
    for column, name in enumerate(DECISION_NAMES[:3]):
        setattr(front, name, result.front_decisions[:, column].tolist())
    front.distance = motion.distance.tolist()  # x_end - x_start (m)
    return msg, front


def main(argv: list[str] | None = None) -> int:
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    from rclpy.node import Node

    from lc_msgs.msg import LaneChangePlan, LaneChangeRequest, ParetoFront, TrafficState

    rclpy.init(args=argv)
    node = Node("rsu_planner")
    log = node.get_logger()
    try:
        config, drivers = scenario_and_drivers(node)
        p = declare_parameters(node, NODE_PARAMETERS, "rsu_planner", "rsu_planner_node.yaml")
        planner_overrides = overrides(node, "planner_overrides", "planner overrides key=value")
        rule = p["selection_rule"]
        settings = load_planner_settings(
            p["planner_file"] or None, planner_overrides + ([f"selection.rule={rule}"] if rule else [])
        )
    except ConfigError as error:
        log.error(str(error))
        rclpy.try_shutdown()
        return EXIT_BAD_INPUT
    # started now, so that its workers are warm (imported, compiled) when the first request comes
    evaluator = SplitEvaluator(p["evaluation_processes"])
    kernels.warm_up()
    if p["warm_up_plan"]:
        warm_up_plan(config, drivers, settings, evaluator, log)
    plan_pub = node.create_publisher(LaneChangePlan, qos.TOPIC_PLAN, qos.latched_qos())
    front_pub = node.create_publisher(ParetoFront, qos.TOPIC_FRONT, qos.latched_qos())
    path_pub = node.create_publisher(Path, qos.TOPIC_PLAN_PATH, qos.latched_qos())
    # the recent states, serialized: each step's costs the planner no more than its stamp;
    # only the one a request plans from is deserialized
    states: dict[int, bytes] = {}
    pending: list = []
    rejections = Rejections(log.warning)

    def answer(request, status: int, reason: str, cause: str) -> None:
        msg = LaneChangePlan(
            status=status, reason=reason, vehicle_id=request.vehicle_id, t0=request.t0, request_id=request.request_id
        )
        msg.header.stamp = request.header.stamp
        plan_pub.publish(msg)
        rejections.reject(f"request: {cause}", f"request {request.request_id}, t0 = {request.t0:.6g} s: {reason}")

    def try_plan() -> None:
        for request in list(pending):
            t_ns = messages.ns_from_seconds(request.t0)
            if t_ns not in states:
                continue
            pending.remove(request)
            try:
                scene = messages.scene_from_state(
                    messages.vehicles_from_cdr(states[t_ns]),
                    request.vehicle_id,
                    request.target_lane,
                    drivers,
                    config["lane_change"]["stage1_leader"],
                )
                state = planning_state(scene, config, settings)
            except (ValueError, SceneInputError) as error:
                answer(request, LaneChangePlan.STATUS_INVALID_INPUT, str(error), kind_of(str(error)))
                continue
            try:
                result = plan(state, settings, evaluator=evaluator)
                plan_msg, front_msg = plan_messages(result, state, request.vehicle_id, t_ns, request.request_id)
            except Exception as error:
                answer(request, LaneChangePlan.STATUS_ERROR, f"planner failed: {error}", "planner failed")
                log.error(traceback.format_exc())
                continue
            if not node.context.ok():  # SIGINT arrived while planning: nothing left to publish on
                log.info(f"stopped while planning for t0 = {request.t0:.2f} s; no plan published")
                return
            plan_pub.publish(plan_msg)
            front_pub.publish(front_msg)
            if result.status == STATUS_OK:
                path = Path()
                path.header.stamp, path.header.frame_id = plan_msg.header.stamp, "road"
                tau = np.linspace(0.0, plan_msg.duration, 31)
                xs, ys = polyval(np.array(plan_msg.x_coeffs), tau), polyval(np.array(plan_msg.y_coeffs), tau)
                for x, y in zip(xs, ys, strict=True):
                    pose = PoseStamped()
                    pose.header = path.header
                    pose.pose.position.x, pose.pose.position.y = float(x), float(y)
                    path.poses.append(pose)
                path_pub.publish(path)
                log.info(
                    f"plan for t0 = {state.t0:.1f} s: t_start {plan_msg.t_start:.1f} s, duration "
                    f"{plan_msg.duration:.1f} s, v_end {plan_msg.v_end:.1f} m/s, J = ({plan_msg.j_lc:.3f}, "
                    f"{plan_msg.j_tf:.3f}), {result.wall_time:.2f} s"
                )
            else:
                log.warning(f"INFEASIBLE at t0 = {state.t0:.1f} s: {result.reason}")

    def on_state(data: bytes) -> None:
        stamp_ns = state_cdr.header_stamp_ns(data)
        if stamp_ns is None:
            rejections.reject("traffic state too short for its header", f"{len(data)} bytes")
            return
        if states and stamp_ns < next(reversed(states)):  # time went back: a new simulation run
            states.clear()
        states[stamp_ns] = data
        while len(states) > STATE_MEMORY:
            states.pop(next(iter(states)))
        if pending:
            try_plan()

    def on_request(msg) -> None:
        problem = validation.request_problem(msg)
        if problem is not None:
            answer(msg, LaneChangePlan.STATUS_INVALID_INPUT, problem[1], problem[0])
        elif len(pending) >= MAX_PENDING:
            answer(msg, LaneChangePlan.STATUS_INVALID_INPUT, f"{MAX_PENDING} requests already wait", "queue full")
        else:
            pending.append(msg)
            try_plan()

    node.create_subscription(TrafficState, qos.TOPIC_STATE, on_state, qos.lockstep_qos(), raw=True)
    node.create_subscription(LaneChangeRequest, qos.TOPIC_REQUEST, on_request, qos.latched_qos())
    try:
        spin_until_stopped(node)
    finally:
        evaluator.close()
        print(f"rsu_planner: rejected messages: {rejections.summary()}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
