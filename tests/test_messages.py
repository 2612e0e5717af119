"""Message checks shared by the nodes (vehicle_sim.messages), on real lc_msgs messages."""

from __future__ import annotations

import math

from lc_msgs.msg import LaneChangePlan


def plan(**fields):
    msg = LaneChangePlan(status=LaneChangePlan.STATUS_OK, t0=300.0, t_start=300.0, t_end=304.3)
    msg.x_coeffs, msg.y_coeffs = [0.0, 20.0, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.5, -0.1, 0.0]
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def test_plan_problem_accepts_usable_plans_and_names_what_is_wrong():
    from vehicle_sim.messages import plan_problem

    assert plan_problem(plan()) is None
    assert plan_problem(plan(status=LaneChangePlan.STATUS_INFEASIBLE, t_start=math.nan)) is None  # nothing to act on
    assert plan_problem(plan(t0=math.inf)) == "non-finite t0 inf"
    assert plan_problem(plan(t_start=math.nan)) == "non-finite t_start nan or t_end 304.3"
    assert plan_problem(plan(t_start=299.0)).startswith("times out of order")  # before its own t0
    assert plan_problem(plan(t_end=300.0)).startswith("times out of order")  # no duration
    bad = plan()
    bad.y_coeffs = [0.0, 0.0, 0.0, math.nan, 0.0, 0.0]
    assert plan_problem(bad) == "non-finite quintic coefficients"
