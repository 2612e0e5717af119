"""What a node checks before it uses a message: one function per message type, shared by all nodes.

Each returns None for a usable message or a short cause (a stable label for
`rejections.Rejections`) and a detail. Bounds are physical or configured, never "whatever
fits in a float": a time outside the simulation's window, a lane change longer than any
planner can produce, a coefficient that would put AV_LC kilometres off the road.
TrafficState bytes are checked by `messages.vehicles_from_cdr` (size, finiteness).
"""

from __future__ import annotations

import math

MAX_SIM_TIME = 1e6  # s: the scenario schema's largest t0 and duration
MAX_PLAN_WAIT = 600.0  # s: t_start - t0 of any plan (the planner's decisions.wait is seconds)
MAX_PLAN_DURATION = 120.0  # s: t_end - t_start (the planner's decisions.duration is seconds)
MAX_POSITION = 1e7  # m: |x| of a plan's start, well beyond any road the simulator builds
MAX_LATERAL = 50.0  # m: |y| of a plan's start or end (a lane change is a few metres)
MAX_COEFFICIENT = 1e6  # |coefficient| of order >= 1 of a plan's quintic (m/s^k)
MAX_ACCELERATION = 50.0  # m/s^2: |acceleration| of a control command (a car's tyres give ~10)
MAX_STEERING = math.pi / 2  # rad: |steering angle| of a control command
LANES = (0, 1)  # lane indices of the two-lane scene (TARGET_LANE, ORIGIN_LANE)
PLAN_STATUS_OK = 0  # lc_msgs/LaneChangePlan.STATUS_OK
PLAN_STATUS_CANCELLED = 4  # lc_msgs/LaneChangePlan.STATUS_CANCELLED: the lane change is dropped
PLAN_STATUS_ABORTED = 5  # lc_msgs/LaneChangePlan.STATUS_ABORTED: quintics like an OK plan
MAX_REPLAN_LATENCY = 5.0  # s: planner.yaml's replan.latency range
PLAN_TIME_TOLERANCE = 1e-9  # s: a plan may not start before its t0 by more than rounding

Problem = tuple[str, str] | None  # (cause, detail)


def _time_problem(name: str, t: float) -> Problem:
    if not math.isfinite(t):
        return f"non-finite {name}", f"{name} = {t}"
    if not 0.0 <= t <= MAX_SIM_TIME:
        return f"{name} out of range", f"{name} = {t:g} s, allowed [0, {MAX_SIM_TIME:g}] s"
    return None


def request_problem(msg) -> Problem:
    """A LaneChangeRequest: t0 within [0, MAX_SIM_TIME], a target lane of the scene, a replan's
    latency finite within [0, MAX_REPLAN_LATENCY]; not both a replan and a cancel."""
    problem = _time_problem("t0", msg.t0)
    if problem is not None:
        return problem
    if msg.target_lane not in LANES:
        return "unknown target lane", f"target_lane = {msg.target_lane}, allowed {LANES}"
    if not (math.isfinite(msg.latency) and 0.0 <= msg.latency <= MAX_REPLAN_LATENCY):
        return "replan latency out of range", f"latency = {msg.latency} s, allowed [0, {MAX_REPLAN_LATENCY:g}] s"
    if msg.replan and msg.cancel:
        detail = f"vehicle {msg.vehicle_id}: replan and cancel both set (a request is one or the other)"
        return "request both replan and cancel", detail
    return None


def plan_problem(msg) -> Problem:
    """A LaneChangePlan: t0 in range; one to follow (STATUS_OK, STATUS_ABORTED) also ordered times t0 <= t_start
    < t_end within MAX_PLAN_WAIT and MAX_PLAN_DURATION, and bounded finite coefficients."""
    problem = _time_problem("t0", msg.t0)
    if problem is not None or msg.status not in (PLAN_STATUS_OK, PLAN_STATUS_ABORTED):
        return problem
    for name in ("t_start", "t_end"):
        problem = _time_problem(name, getattr(msg, name))
        if problem is not None:
            return problem
    if not msg.t0 - PLAN_TIME_TOLERANCE <= msg.t_start < msg.t_end:
        return "plan times out of order", f"t0 {msg.t0}, t_start {msg.t_start}, t_end {msg.t_end}"
    if msg.t_start - msg.t0 > MAX_PLAN_WAIT:
        return "plan wait too long", f"t_start - t0 = {msg.t_start - msg.t0:g} s > {MAX_PLAN_WAIT:g} s"
    if msg.t_end - msg.t_start > MAX_PLAN_DURATION:
        return "plan too long", f"t_end - t_start = {msg.t_end - msg.t_start:g} s > {MAX_PLAN_DURATION:g} s"
    coefficients = (*msg.x_coeffs, *msg.y_coeffs)
    if not all(math.isfinite(c) for c in coefficients):
        return "non-finite quintic coefficients", ""
    x0, y0 = msg.x_coeffs[0], msg.y_coeffs[0]
    higher = (*msg.x_coeffs[1:], *msg.y_coeffs[1:])
    if abs(x0) > MAX_POSITION or abs(y0) > MAX_LATERAL or any(abs(c) > MAX_COEFFICIENT for c in higher):
        return "quintic coefficients out of range", f"x {list(msg.x_coeffs)}, y {list(msg.y_coeffs)}"
    duration = msg.t_end - msg.t_start
    y_end = sum(c * duration**k for k, c in enumerate(msg.y_coeffs))
    if abs(y_end) > MAX_LATERAL:
        return "plan ends off the road", f"y(t_end) = {y_end:g} m, allowed |y| <= {MAX_LATERAL:g} m"
    return None


def command_problem(msg) -> Problem:
    """A ControlCommand: finite, bounded acceleration and steering angle."""
    if not (math.isfinite(msg.acceleration) and math.isfinite(msg.steering_angle)):
        return "non-finite control command", f"a = {msg.acceleration}, steer = {msg.steering_angle}"
    if abs(msg.acceleration) > MAX_ACCELERATION or abs(msg.steering_angle) > MAX_STEERING:
        return "control command out of range", f"a = {msg.acceleration:g} m/s^2, steer = {msg.steering_angle:g} rad"
    return None
