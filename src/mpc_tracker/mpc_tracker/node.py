"""mpc_tracker node: tracks the RSU's plan with the LTV-MPC, one command per simulation step.

Subscribes /rsu/plan (transient-local) and /traffic/state; from the plan's t_start it
answers every state with an /av_lc/control command stamped with that state's time, and
keeps the target lane centre after t_end. Malformed messages are logged and skipped.
"""

from __future__ import annotations

import sys

import numpy as np
from vehicle_sim.config_io import EXIT_BAD_INPUT, ConfigError, Field
from vehicle_sim.rejections import Rejections, kind_of
from vehicle_sim.ros_shell import declare_parameters, overrides, spin_until_stopped

from mpc_tracker.mpc import LtvMpc
from mpc_tracker.reference import reference_from_quintic
from mpc_tracker.settings import load_mpc_settings
from vehicle_sim import messages, qos, state_cdr, validation

EARLY_PLANS = 100  # plans kept while their request has not been seen
# the node's own ROS parameters; their values are in config/mpc_tracker_node.yaml
NODE_PARAMETERS = {
    "mpc_file": Field(str, "", "", "tracker parameters YAML ('' = the shipped mpc.yaml)"),
    "hold_after": Field(float, 120.0, "s", "lane-keeping reference kept after t_end", 0.0, 3600.0),
}


def main(argv: list[str] | None = None) -> int:
    import rclpy
    from rclpy.node import Node

    from lc_msgs.msg import ControlCommand, LaneChangePlan, LaneChangeRequest, TrafficState

    rclpy.init(args=argv)
    node = Node("mpc_tracker")
    log = node.get_logger()
    try:
        p = declare_parameters(node, NODE_PARAMETERS, "mpc_tracker", "mpc_tracker_node.yaml")
        p["overrides"] = overrides(node, "overrides", "tracker overrides key=value")
        settings = load_mpc_settings(p["mpc_file"] or None, p["overrides"])
    except ConfigError as error:
        log.error(str(error))
        rclpy.try_shutdown()
        return EXIT_BAD_INPUT
    control_pub = node.create_publisher(ControlCommand, qos.TOPIC_CONTROL, qos.lockstep_qos())
    rejections = Rejections(log.warning)
    # the plan being tracked and what belongs to it: dropped with it (a new plan, a new run)
    active: dict = {"plan": None, "reference": None, "mpc": None, "answered": set()}
    latest: dict = {"state": None, "t_ns": None}
    requests: dict[int, int] = {}  # vehicle id -> id of its latest lane-change request
    early: dict[int, object] = {}  # plans that came before their request (topics are not ordered), by request id

    def drop(why: str) -> None:
        if active["plan"] is not None:
            log.info(f"stopped tracking the plan for request {active['plan'].request_id}: {why}")
        active.update(plan=None, reference=None, mpc=None, answered=set())

    def on_request(msg) -> None:
        if validation.request_problem(msg) is None:
            requests[msg.vehicle_id] = msg.request_id
            if msg.request_id in early:
                on_plan(early.pop(msg.request_id))

    def on_plan(msg) -> None:
        problem = validation.plan_problem(msg)
        if problem is not None:
            rejections.reject(f"plan: {problem[0]}", problem[1])
            return
        if requests.get(msg.vehicle_id) != msg.request_id:
            early[msg.request_id] = msg  # its request may still be on its way; an older one is superseded
            while len(early) > EARLY_PLANS:
                early.pop(next(iter(early)))
            rejections.reject("plan for no outstanding request (yet)", f"request {msg.request_id}")
            return
        current = active["plan"]
        if current is not None and current.request_id == msg.request_id:
            return  # the same answer again (a late joiner's transient-local copy)
        if msg.status != validation.PLAN_STATUS_OK:
            drop(f"plan status {msg.status}: {msg.reason}")
            return
        reference = reference_from_quintic(
            np.array(msg.x_coeffs),
            np.array(msg.y_coeffs),
            msg.t_start,
            msg.t_end,
            settings["sample_time"],
            settings["wheelbase"],
            hold_after=p["hold_after"],
        )
        active.update(plan=msg, reference=reference, mpc=LtvMpc(settings), answered=set())
        log.info(f"tracking the plan from t_start {msg.t_start:.1f} s to t_end {msg.t_end:.1f} s")
        if latest["state"] is not None:  # the state at t_start may have come before the plan
            on_state(latest["state"])

    def on_state(data: bytes) -> None:
        t_ns = state_cdr.header_stamp_ns(data)
        if t_ns is None:
            rejections.reject("traffic state too short for its header", f"{len(data)} bytes")
            return
        if latest["t_ns"] is not None and t_ns < latest["t_ns"]:
            drop("the simulation time went back (a new run)")
        latest.update(state=data, t_ns=t_ns)
        plan = active["plan"]
        if plan is None:
            return
        try:
            av_lc = messages.vehicle_from_cdr(data, plan.vehicle_id)  # arrays of one vehicle
        except ValueError as error:
            rejections.reject(f"traffic state: {kind_of(str(error))}", str(error))
            return
        t = messages.seconds_from_ns(t_ns)
        if t < plan.t_start - 1e-9 or t_ns in active["answered"]:
            return
        active["answered"].add(t_ns)
        mpc = active["mpc"]
        if mpc.steps == 0:  # stage switch: continue from IDM's acceleration
            mpc.take_over(float(av_lc.a[0]))
        state = np.array([av_lc.x_front[0], av_lc.y_front[0], av_lc.heading[0], av_lc.v[0]])
        window = active["reference"].window(t, settings["prediction_horizon"] + 1, settings["sample_time"])
        result = mpc.control(state, window)
        if result.fallback:
            log.warning(f"t = {t:.2f} s: {result.status}")
        command = ControlCommand(vehicle_id=plan.vehicle_id, acceleration=result.accel, steering_angle=result.steer)
        command.header.stamp = messages.stamp(t_ns)
        control_pub.publish(command)

    node.create_subscription(LaneChangeRequest, qos.TOPIC_REQUEST, on_request, qos.latched_qos())
    node.create_subscription(LaneChangePlan, qos.TOPIC_PLAN, on_plan, qos.plan_reader_qos())
    # serialized: the tracker reads AV_LC's fields from the bytes (vehicle_sim.state_cdr)
    node.create_subscription(TrafficState, qos.TOPIC_STATE, on_state, qos.lockstep_qos(), raw=True)
    spin_until_stopped(node)
    print(f"mpc_tracker: rejected messages: {rejections.summary()}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
