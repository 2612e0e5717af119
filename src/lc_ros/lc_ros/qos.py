"""QoS profiles of the project's topics (the README's QoS table says why)."""

from __future__ import annotations

LOCKSTEP_DEPTH = 100  # messages kept per reader: far more than one step ever queues


def reliable(depth: int, transient_local: bool):
    """A reliable, keep-last profile; transient-local (late joiners get the last messages) or volatile."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local else DurabilityPolicy.VOLATILE,
    )


def lockstep_qos():
    """Every step's state and command: reliable, kept until read (the simulator waits for them)."""
    return reliable(LOCKSTEP_DEPTH, transient_local=False)


def latched_qos():
    """Plans, fronts and requests: reliable and transient-local, so late joiners get the last one."""
    return reliable(1, transient_local=True)


def queue_qos():
    """Requests and plans, written and read: reliable and transient-local with a deep history.
    Several vehicles' requests and their answers (and a receding run's replans) can follow each
    other faster than a busy reader (the recorder) takes them: none may be replaced unread, and a
    flood of plans a node ignores must not displace the one it waits for."""
    return reliable(LOCKSTEP_DEPTH, transient_local=True)


def intake_qos():
    """The planner's request reader: reliable, transient-local, keep-all. Nothing is replaced
    unread in it, however long a plan takes (a flood of 20 000 arrives whole); a request can be
    lost only in its sender's own writer history, before the planner can see it."""
    from rclpy.qos import HistoryPolicy

    profile = reliable(1, transient_local=True)
    profile.history = HistoryPolicy.KEEP_ALL
    return profile


TOPIC_CLOCK = "/clock"
TOPIC_STATE = "/traffic/state"
TOPIC_REQUEST = "/rsu/lane_change_request"
TOPIC_PLAN = "/rsu/plan"
TOPIC_FRONT = "/rsu/pareto_front"
TOPIC_CONTROL = "/av_lc/control"
TOPIC_DRIVERS = "/traffic/drivers"
TOPIC_EVENTS = "/traffic/events"  # lc_msgs/VehicleEvent: what a vehicle did on its own (the watchdog)
TOPIC_MARKERS = "/viz/vehicles"
TOPIC_PLAN_PATH = "/viz/plan_path"
TOPIC_ADVICE = "/rsu/merge_advice"  # lc_msgs/MergeAdvice: with each OK plan at a lane drop (merge sequencing)
