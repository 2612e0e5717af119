"""The planner's answer as lc_msgs messages: a LaneChangePlan and its ParetoFront from a PlanResult."""

from __future__ import annotations

from functools import cache

from lc_ros import messages
from rsu_planner.settings import DECISION_NAMES

SELECTIONS = {"min_norm": 0, "leftmost": 1, "weighted_sum": 2}  # LaneChangePlan.SELECTION_*


@cache
def status_names() -> dict[int, str]:
    """LaneChangePlan's status codes -> their names without STATUS_ (OK, INFEASIBLE, ..., REJECTED)."""
    from lc_msgs.msg import LaneChangePlan

    names = [name for name in dir(LaneChangePlan) if name.startswith("STATUS_")]
    return {getattr(LaneChangePlan, name): name.removeprefix("STATUS_") for name in names}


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


def decision_message(decision, vehicle_id: int, stamp_ns: int, request_id: int, effective_time: float, rule: str):
    """The receding-horizon RSU's answer to a replan: the active plan after `decision` (as it
    was made: its own t0 and quintics), STATUS_ABORTED for a return path, STATUS_CANCELLED
    without one; revision, action and effective time of the answer."""
    from lc_msgs.msg import LaneChangePlan

    msg = LaneChangePlan()
    msg.header.stamp = messages.stamp(stamp_ns)
    msg.request_id, msg.vehicle_id = request_id, vehicle_id
    msg.action, msg.reason, msg.effective_time, msg.follow_after = (
        decision.action,
        decision.reason,
        effective_time,
        True,
    )
    msg.selection = SELECTIONS[rule]
    msg.planner_wall_time = float(decision.wall_time)
    msg.evaluations = int(decision.result.evaluations) if decision.result is not None else 0
    a = decision.plan
    if a is None:
        msg.status, msg.t0 = LaneChangePlan.STATUS_CANCELLED, messages.seconds_from_ns(stamp_ns)
        return msg
    msg.status = LaneChangePlan.STATUS_ABORTED if a.aborting else LaneChangePlan.STATUS_OK
    msg.revision = a.revision
    msg.t0, msg.t_start, msg.t_end = a.t_plan, a.t_start, a.t_end
    msg.wait, msg.duration, msg.v_end = a.t_start - a.t_plan, a.t_end - a.t_start, float(a.decisions[2])
    msg.x_coeffs = [float(c) for c in a.x_coeffs]
    msg.y_coeffs = [float(c) for c in a.y_coeffs]
    msg.x_start, msg.y_start = msg.x_coeffs[0], msg.y_coeffs[0]
    msg.distance = float(sum(c * msg.duration**k for k, c in enumerate(msg.x_coeffs[1:], start=1)))
    msg.j_lc, msg.j_tf = a.j_lc, a.j_tf
    return msg
