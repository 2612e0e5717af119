"""mpc_tracker node: tracks the RSU's plan with the LTV-MPC, one command per simulation step.

Subscribes /rsu/plan (transient-local) and /traffic/state; from the plan's t_start it
answers every state with an /av_lc/control command stamped with that state's time, and
keeps the target lane centre after t_end. The decisions are mpc_tracker.service.
TrackerService's (ROS-free, unit-tested); this node moves messages. Malformed messages are
counted and logged per cause, never fatal.
"""

from __future__ import annotations

import sys

import rclpy
from lc_ros.config_io import EXIT_BAD_INPUT
from lc_ros.ros_shell import declare_parameters, overrides, spin_until_stopped, start_node
from rclpy.node import Node

from lc_msgs.msg import ControlCommand, LaneChangePlan, LaneChangeRequest, TrafficState
from lc_ros import messages, qos, signed_messages
from mpc_tracker.node_parameters import NODE_PARAMETERS
from mpc_tracker.service import TrackerService
from mpc_tracker.settings import load_mpc_settings


class MpcTrackerNode(Node):
    """AV_LC's tracker: a TrackerService behind the request, plan, state and command topics."""

    def __init__(self):
        super().__init__("mpc_tracker")
        p = declare_parameters(self, NODE_PARAMETERS, "mpc_tracker", "mpc_tracker_node.yaml")
        settings = load_mpc_settings(p["mpc_file"] or None, overrides(self, "overrides", "tracker overrides key=value"))
        log = self.get_logger()
        self.service = TrackerService(settings, p["hold_after"], log.info, log.warning, p["lane_width"])
        # with keys: plans, states and requests checked, commands signed (lc_ros.signed_messages)
        self.signer, self.verifier = signed_messages.node_signer(p), signed_messages.node_verifier(p)
        self.control_pub = self.create_publisher(ControlCommand, qos.TOPIC_CONTROL, qos.lockstep_qos())
        self.create_subscription(LaneChangeRequest, qos.TOPIC_REQUEST, self.on_request, qos.queue_qos())
        self.create_subscription(LaneChangePlan, qos.TOPIC_PLAN, self.on_plan, qos.queue_qos())
        # serialized: the tracker reads AV_LC's fields from the bytes (lc_ros.state_cdr)
        self.create_subscription(TrafficState, qos.TOPIC_STATE, self.on_state, qos.lockstep_qos(), raw=True)

    def on_request(self, msg) -> None:
        if not signed_messages.rejected(msg, self.verifier, signed_messages.node_now(self), self.service.rejections):
            self.publish(self.service.on_request(msg))

    def on_plan(self, msg) -> None:
        if not signed_messages.rejected(msg, self.verifier, signed_messages.node_now(self), self.service.rejections):
            self.publish(self.service.on_plan(msg))

    def on_state(self, data: bytes) -> None:
        now = signed_messages.node_now(self)
        if not signed_messages.state_rejected(data, self.verifier, now, self.service.rejections):
            self.publish(self.service.on_state(data))

    def publish(self, commands: list) -> None:
        """Each command, signed with AV_LC's key at the time of the state it answers (with keys)."""
        for command in commands:
            if self.signer is not None:
                signed_messages.sign(command, self.signer, messages.ns_from_stamp(command.header.stamp))
            self.control_pub.publish(command)


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv)
    node = start_node(MpcTrackerNode, "mpc_tracker")
    if node is None:
        return EXIT_BAD_INPUT
    spin_until_stopped(node)
    print(f"mpc_tracker: rejected messages: {node.service.rejections.summary()}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
