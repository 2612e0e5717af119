"""QoS profiles of the project's topics (the README's QoS table says why)."""

from __future__ import annotations


def lockstep_qos():
    """Every step's state and command: reliable, kept until read (the simulator waits for them)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def latched_qos():
    """Plans, fronts and requests: reliable and transient-local, so late joiners get the last one."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


TOPIC_CLOCK = "/clock"
TOPIC_STATE = "/traffic/state"
TOPIC_REQUEST = "/rsu/lane_change_request"
TOPIC_PLAN = "/rsu/plan"
TOPIC_FRONT = "/rsu/pareto_front"
TOPIC_CONTROL = "/av_lc/control"
TOPIC_MARKERS = "/viz/vehicles"
TOPIC_PLAN_PATH = "/viz/plan_path"
