"""Message checks shared by the nodes (vehicle_sim.messages), on real lc_msgs messages."""

from __future__ import annotations

import math

import pytest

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


def test_vehicle_markers_one_box_per_vehicle_coloured_by_role():
    """Every vehicle is drawn once: AV_LC as a CUBE with its heading, the others as one
    CUBE_LIST per role and size, each in its role's colour; the markers are refilled each step."""
    import numpy as np
    from vehicle_sim.messages import ROLE_COLOURS, VehicleMarkers, traffic_state_msg
    from visualization_msgs.msg import Marker

    roles = np.array([0, 1, 0, 2, 3, 0])
    length = np.array([5.0, 5.0, 5.0, 5.0, 5.0, 12.0])  # the last HV is a longer vehicle
    n = roles.size
    heading = np.where(roles == 2, 0.1, 0.0)
    markers = VehicleMarkers()
    for step in range(2):
        x = np.arange(n) * 30.0 + step
        state = traffic_state_msg(
            10**9 * (step + 1),
            np.arange(1, n + 1),
            np.zeros(n),
            roles,
            x,
            np.zeros(n),
            heading,
            np.full(n, 20.0),
            np.zeros(n),
            np.zeros(n),
            length,
            np.full(n, 2.0),
        )
        drawn = markers(state).markers
        lists = [m for m in drawn if m.type == Marker.CUBE_LIST]
        (cube,) = [m for m in drawn if m.type == Marker.CUBE]
        assert sum(len(m.points) for m in lists) == n - 1  # everyone but AV_LC, once
        assert len(lists) == 4  # HV 5 m, AV, stopped, HV 12 m
        by_colour = {(round(m.color.r, 3), round(m.color.g, 3), round(m.color.b, 3)): m for m in lists}
        assert {tuple(round(c, 3) for c in ROLE_COLOURS[r]) for r in (0, 1, 3)} == set(by_colour)
        long_hv = [m for m in lists if m.scale.x == 12.0]
        assert len(long_hv) == 1 and long_hv[0].points[0].x == pytest.approx(state.vehicles[5].x)
        assert cube.pose.orientation.z == pytest.approx(math.sin(0.05))
        assert cube.pose.position.x == pytest.approx(state.vehicles[3].x)
        assert all(m.header.stamp.sec == step + 1 for m in drawn)


def test_recorder_takes_each_messages_sim_time_stamp_markers_included():
    """publish_time is the sim-time stamp: a Header's or /clock's first field, a MarkerArray's
    first marker's (the replay paces by it; with the receive time a replay waited for ever)."""
    from paretolane.recorder import TOPICS
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from vehicle_sim.messages import STAMP_FIRST, STAMP_OF_FIRST_ELEMENT, header_stamp_ns
    from visualization_msgs.msg import Marker, MarkerArray

    from vehicle_sim import messages, qos

    stamp_ns = 300 * 10**9 + 100_000_000
    clock = serialize_message(Clock(clock=messages.stamp(stamp_ns)))
    assert header_stamp_ns(clock, STAMP_FIRST) == stamp_ns
    markers = MarkerArray(markers=[Marker(), Marker()])
    for marker in markers.markers:
        marker.header.stamp = messages.stamp(stamp_ns)
    assert header_stamp_ns(serialize_message(markers), STAMP_OF_FIRST_ELEMENT) == stamp_ns
    assert header_stamp_ns(serialize_message(MarkerArray()), STAMP_OF_FIRST_ELEMENT) is None
    assert TOPICS[qos.TOPIC_MARKERS][2] == STAMP_OF_FIRST_ELEMENT
