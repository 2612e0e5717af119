"""Message checks shared by the nodes (lc_ros.messages), on real lc_msgs messages."""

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
    from lc_ros.validation import plan_problem

    def cause(**fields):
        problem = plan_problem(plan(**fields))
        return None if problem is None else problem[0]

    assert cause() is None
    assert cause(status=LaneChangePlan.STATUS_INFEASIBLE, t_start=math.nan) is None  # nothing to act on
    assert cause(t0=math.inf) == "non-finite t0"
    assert cause(t0=1e300) == "t0 out of range"  # it once crashed the planner (ns overflow)
    assert cause(t0=-1.0) == "t0 out of range"
    assert cause(t_start=math.nan) == "non-finite t_start"
    assert cause(t_start=299.0) == "plan times out of order"  # before its own t0
    assert cause(t_end=300.0) == "plan times out of order"  # no duration
    assert cause(t0=0.0, t_start=0.0, t_end=1e5) == "plan too long"  # it once made the tracker allocate 73 TiB
    assert cause(t_start=1000.0, t_end=1004.0) == "plan wait too long"
    bad = plan()
    bad.y_coeffs = [0.0, 0.0, 0.0, math.nan, 0.0, 0.0]
    assert plan_problem(bad)[0] == "non-finite quintic coefficients"
    bad.y_coeffs = [0.0, 0.0, 0.0, 1e9, 0.0, 0.0]
    assert plan_problem(bad)[0] == "quintic coefficients out of range"
    bad.y_coeffs = [0.0, 0.0, 0.0, 10.0, 0.0, 0.0]  # 10 tau^3: 795 m sideways at t_end
    assert plan_problem(bad)[0] == "plan ends off the road"


def test_request_and_command_problems():
    from lc_ros.validation import command_problem, request_problem

    from lc_msgs.msg import ControlCommand, LaneChangeRequest

    assert request_problem(LaneChangeRequest(t0=300.0, target_lane=0)) is None
    assert request_problem(LaneChangeRequest(t0=1e300, target_lane=0))[0] == "t0 out of range"
    assert request_problem(LaneChangeRequest(t0=math.nan, target_lane=0))[0] == "non-finite t0"
    assert request_problem(LaneChangeRequest(t0=300.0, target_lane=7))[0] == "unknown target lane"
    assert command_problem(ControlCommand(acceleration=1.0, steering_angle=0.01)) is None
    assert command_problem(ControlCommand(acceleration=math.inf))[0] == "non-finite control command"
    assert command_problem(ControlCommand(acceleration=1e4))[0] == "control command out of range"


def test_rejections_log_each_cause_once_then_at_powers_of_ten():
    from lc_ros.rejections import Rejections

    lines = []
    rejections = Rejections(lines.append)
    for _ in range(250):
        rejections.reject("plan: non-finite t0", "t0 = nan")
    rejections.reject("request: unknown target lane")
    assert lines == [
        "ignored plan: non-finite t0 (t0 = nan)",
        "ignored plan: non-finite t0 (t0 = nan) [10 so far]",
        "ignored plan: non-finite t0 (t0 = nan) [100 so far]",
        "ignored request: unknown target lane",
    ]
    assert rejections.total == 251 and "plan: non-finite t0: 250" in rejections.summary()
    from lc_ros.rejections import kind_of

    assert (
        kind_of("non-finite v for vehicle 12") == kind_of("non-finite v for vehicle 7") == "non-finite v for vehicle N"
    )
    assert kind_of("t0 = 1e+300 s, allowed [0, 1e+06] s") == "t0 = N s, allowed [N, N] s"


def test_vehicle_markers_one_box_per_vehicle_coloured_by_role():
    """Every vehicle is drawn once: AV_LC as a CUBE with its heading, the others as one
    CUBE_LIST per role and size, each in its role's colour; the markers are refilled each step."""
    import numpy as np
    from lc_ros.messages import ROLE_COLOURS, VehicleMarkers, state_columns, traffic_state_msg
    from visualization_msgs.msg import Marker

    roles = np.array([0, 1, 0, 2, 3, 0])
    length = np.array([5.0, 5.0, 5.0, 5.0, 5.0, 12.0])  # the last HV is a longer vehicle
    n = roles.size
    heading = np.where(roles == 2, 0.1, 0.0)
    markers = VehicleMarkers()
    for step in range(2):
        x = np.arange(n) * 30.0 + step
        columns = state_columns(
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
        state = traffic_state_msg(10**9 * (step + 1), columns)
        drawn = markers(10**9 * (step + 1), columns).markers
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
        assert all(m.header.stamp.sec == step + 1 and m.header.frame_id == "road" for m in drawn)


def test_recorder_takes_each_messages_sim_time_stamp_markers_included():
    """publish_time is the sim-time stamp: a Header's or /clock's first field, a MarkerArray's
    first marker's (the replay paces by it; with the receive time a replay waited for ever)."""
    from lc_ros.state_cdr import STAMP_FIRST, STAMP_OF_FIRST_ELEMENT, header_stamp_ns
    from paretolane.recording.recorder import TOPICS
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from visualization_msgs.msg import Marker, MarkerArray

    from lc_ros import messages, qos

    stamp_ns = 300 * 10**9 + 100_000_000
    clock = serialize_message(Clock(clock=messages.stamp(stamp_ns)))
    assert header_stamp_ns(clock, STAMP_FIRST) == stamp_ns
    markers = MarkerArray(markers=[Marker(), Marker()])
    for marker in markers.markers:
        marker.header.stamp = messages.stamp(stamp_ns)
    assert header_stamp_ns(serialize_message(markers), STAMP_OF_FIRST_ELEMENT) == stamp_ns
    assert header_stamp_ns(serialize_message(MarkerArray()), STAMP_OF_FIRST_ELEMENT) is None
    assert TOPICS[qos.TOPIC_MARKERS][2] == STAMP_OF_FIRST_ELEMENT


def _random_state(rng, frame_id: str, n: int):
    from lc_ros.messages import traffic_state_msg
    from lc_ros.state_cdr import FLOAT_FIELDS

    columns = {"id": rng.integers(0, 2**32, n), "lane": rng.integers(-128, 128, n), "role": rng.integers(0, 256, n)}
    columns |= {name: rng.normal(size=n) for name in FLOAT_FIELDS}
    msg = traffic_state_msg(301_500_000_000, columns)
    msg.header.frame_id = frame_id
    return columns, msg


@pytest.mark.parametrize("frame_id", ["road", "", "a", "abcd", "abcdefgh"])  # every alignment of the vehicles
@pytest.mark.parametrize("n", [0, 1, 2, 7])
@pytest.mark.parametrize("signer", ["", "sim", "simulator"])  # every alignment of the auth's numbers
def test_traffic_state_cdr_equals_rclpy_serialization(frame_id, n, signer):
    """numpy's CDR bytes are rclpy's (its padding bytes aside, which rclpy leaves unset) and
    read back the same, their auth too; rclpy's bytes decode to the same columns."""
    import numpy as np
    from rclpy.serialization import deserialize_message, serialize_message

    from lc_msgs.msg import Signature, TrafficState
    from lc_ros import state_cdr

    columns, msg = _random_state(np.random.default_rng(n), frame_id, n)
    auth = (signer, -7 if signer else 0, 2**63 + 5 if signer else 0, bytes(range(71)) if signer else b"")
    msg.auth = Signature(signer=auth[0], generation_ns=auth[1], sequence=auth[2], signature=auth[3])
    reference = bytes(serialize_message(msg))
    encoded = state_cdr.encode(301_500_000_000, frame_id, columns)
    if signer:
        encoded = state_cdr.with_auth(encoded, *auth)
    assert len(encoded) == len(reference)
    back = deserialize_message(encoded, TrafficState)
    assert back.header == msg.header and back.vehicles == msg.vehicles and back.auth == msg.auth
    assert state_cdr.auth_of(reference) == state_cdr.auth_of(encoded) == auth
    assert state_cdr.signed_part(encoded) == state_cdr.encode(301_500_000_000, frame_id, columns)[
        : len(state_cdr.signed_part(encoded))
    ] and state_cdr.auth_of(state_cdr.signed_part(encoded)) == ("", 0, 0, b"")
    for data in (reference, encoded):
        t_ns, frame, decoded = state_cdr.decode(data, 100)
        assert t_ns == 301_500_000_000 and frame == frame_id
        assert all(np.array_equal(decoded[name], columns[name]) for name in state_cdr.FIELDS)


def test_traffic_state_cdr_big_endian_and_malformed_bytes():
    import numpy as np
    from lc_ros.messages import vehicle_from_cdr, vehicles_from_cdr
    from rclpy.serialization import serialize_message

    from lc_ros import state_cdr

    columns, msg = _random_state(np.random.default_rng(3), "road", 3)
    little = bytes(serialize_message(msg))
    big = bytearray(b"\x00\x00\x00\x00") + little[4:]  # swap every field's bytes by hand
    for offset, size in [(4, 4), (8, 4), (12, 4), (24, 4)]:
        big[offset : offset + size] = big[offset : offset + size][::-1]
    for k in range(3):
        start = 4 + 24 + 72 * k
        big[start : start + 4] = big[start : start + 4][::-1]
        for f in range(8):
            at = start + 8 + 8 * f
            big[at : at + 8] = big[at : at + 8][::-1]
    _, _, decoded = state_cdr.decode(bytes(big), 100)
    assert all(np.array_equal(decoded[name], columns[name]) for name in state_cdr.FIELDS)
    with pytest.raises(ValueError, match="malformed TrafficState: 10 bytes, too short for its header"):
        vehicles_from_cdr(little[:10])
    with pytest.raises(ValueError, match="3 vehicles need 244"):
        vehicles_from_cdr(state_cdr.signed_part(little)[:-1])
    for cut in (1, 20, len(little) - 246):  # in its signature, its numbers, its signer
        with pytest.raises(ValueError, match="malformed auth"):
            state_cdr.auth_of(little[:-cut])
    with pytest.raises(ValueError, match="oversized TrafficState: 3 vehicles > 2"):
        state_cdr.decode(little, 2)
    with pytest.raises(ValueError, match="vehicle 7 not in the traffic state"):
        vehicle_from_cdr(little, 7)
    columns["v"][1] = np.nan
    msg.vehicles[1].v = float("nan")
    with pytest.raises(ValueError, match=f"non-finite v for vehicle {int(columns['id'][1])}"):
        vehicles_from_cdr(bytes(serialize_message(msg)))
    one = vehicle_from_cdr(bytes(serialize_message(msg)), int(columns["id"][2]))  # only its own fields checked
    assert one.ids.tolist() == [int(columns["id"][2])] and one.v[0] == columns["v"][2]


@pytest.mark.parametrize("frame_id", ["", "a", "road", "abcdefg", "abcdefgh", "ü" * 5])  # every alignment of request_id
@pytest.mark.parametrize("seed", range(4))
def test_a_request_read_from_its_cdr_equals_rclpys_deserialization(frame_id, seed):
    """lc_ros.request_cdr reads what rclpy wrote, for any field values (extremes included)."""
    import random

    from lc_ros.request_cdr import request_from_cdr
    from rclpy.serialization import deserialize_message, serialize_message

    from lc_msgs.msg import LaneChangeRequest

    rng = random.Random(seed)
    msg = LaneChangeRequest(
        request_id=rng.choice([0, 2**64 - 1, rng.randrange(2**64)]),
        vehicle_id=rng.choice([0, 2**32 - 1, rng.randrange(2**32)]),
        target_lane=rng.randrange(-128, 128),
        t0=rng.choice([0.0, -1e300, math.inf, rng.gauss(0.0, 1e3)]),
        replan=bool(seed % 2),
        latency=rng.gauss(0.0, 1.0),
        cancel=bool(seed // 2),
    )
    msg.header.stamp.sec, msg.header.stamp.nanosec = rng.randrange(-(2**31), 2**31), rng.randrange(2**32)
    msg.header.frame_id = frame_id
    if seed:  # signed, its numbers at every alignment
        msg.auth.signer, msg.auth.generation_ns = "simulator"[: 2 * seed + 1], rng.randrange(-(2**63), 2**63)
        msg.auth.sequence, msg.auth.signature = rng.randrange(2**64), bytes(rng.randrange(256) for _ in range(72))
    data = bytes(serialize_message(msg))
    assert request_from_cdr(data) == deserialize_message(data, LaneChangeRequest) == msg


def test_a_request_in_big_endian_cdr_and_bytes_that_are_none_are_told_apart():
    from lc_ros.request_cdr import request_from_cdr
    from rclpy.serialization import serialize_message

    from lc_msgs.msg import LaneChangeRequest

    msg = LaneChangeRequest(request_id=7, vehicle_id=9, target_lane=-1, t0=300.5, latency=0.25, cancel=True)
    msg.header.stamp.sec, msg.header.frame_id = 300, "road"
    little = bytes(serialize_message(msg))
    big = bytearray(b"\x00\x00\x00\x00") + little[4:]  # by hand: stamp, length, "road", request_id at 28, ...
    for offset, size in [(4, 4), (8, 4), (12, 4), (28, 8), (36, 4), (44, 8), (60, 8), (72, 4)]:  # 72: the signer
        big[offset : offset + size] = big[offset : offset + size][::-1]
    assert request_from_cdr(bytes(big)) == msg
    for bad, problem in [
        (b"", "0 bytes"),
        (little[:10], "10 bytes"),
        (little[:-1], f"{len(little) - 1} bytes"),
        (little[:12] + b"\xff\xff\xff\xff" + little[16:], "frame_id length 4294967295"),
        (little[:16] + b"\xff" + little[17:], "not a LaneChangeRequest"),  # frame_id not UTF-8
    ]:
        with pytest.raises(ValueError, match=problem):
            request_from_cdr(bad)
