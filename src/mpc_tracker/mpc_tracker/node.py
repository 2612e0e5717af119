"""mpc_tracker node: tracks the RSU's plan with the LTV-MPC, one command per simulation step.

Subscribes /rsu/plan (transient-local) and /traffic/state; from the plan's t_start it
answers every state with an /av_lc/control command stamped with that state's time, and
keeps the target lane centre after t_end. Malformed messages are logged and skipped.
"""

from __future__ import annotations

import sys

import numpy as np
from vehicle_sim.config_io import EXIT_BAD_INPUT, ConfigError, Field
from vehicle_sim.ros_shell import declare_parameters, overrides, spin_until_stopped

from mpc_tracker.mpc import LtvMpc
from mpc_tracker.reference import reference_from_quintic
from mpc_tracker.settings import load_mpc_settings
from vehicle_sim import messages, qos

# the node's own ROS parameters; their values are in config/mpc_tracker_node.yaml
NODE_PARAMETERS = {
    "mpc_file": Field(str, "", "", "tracker parameters YAML ('' = the shipped mpc.yaml)"),
    "hold_after": Field(float, 120.0, "s", "lane-keeping reference kept after t_end", 0.0, 3600.0),
}


def main(argv: list[str] | None = None) -> int:
    import rclpy
    from rclpy.node import Node

    from lc_msgs.msg import ControlCommand, LaneChangePlan, TrafficState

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
    active: dict = {"plan": None, "reference": None, "mpc": None, "latest_state": None}

    def on_plan(msg) -> None:
        problem = messages.plan_problem(msg)
        if problem is not None:
            log.warning(f"ignored a malformed plan: {problem}")
            return
        if msg.status != messages.PLAN_STATUS_OK:
            active.update(plan=None, reference=None, mpc=None)
            log.info(f"plan status {msg.status}: {msg.reason}; nothing to track")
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
        active.update(plan=msg, reference=reference, mpc=LtvMpc(settings))
        log.info(f"tracking the plan from t_start {msg.t_start:.1f} s to t_end {msg.t_end:.1f} s")
        if active["latest_state"] is not None:  # the state at t_start may have come before the plan
            on_state(active["latest_state"])

    answered: set[int] = set()

    def on_state(data: bytes) -> None:
        active["latest_state"] = data
        plan = active["plan"]
        if plan is None:
            return
        try:
            av_lc = messages.vehicle_from_cdr(data, plan.vehicle_id)  # arrays of one vehicle
        except ValueError as error:
            log.warning(f"ignored a traffic state: {error}")
            return
        t_ns = av_lc.t_ns
        t = messages.seconds_from_ns(t_ns)
        if t < plan.t_start - 1e-9 or t_ns in answered:
            return
        answered.add(t_ns)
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

    node.create_subscription(LaneChangePlan, qos.TOPIC_PLAN, on_plan, qos.latched_qos())
    # serialized: the tracker reads AV_LC's fields from the bytes (vehicle_sim.state_cdr)
    node.create_subscription(TrafficState, qos.TOPIC_STATE, on_state, qos.lockstep_qos(), raw=True)
    spin_until_stopped(node)
    return 0


if __name__ == "__main__":
    sys.exit(main())
