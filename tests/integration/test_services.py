"""The planner's and the tracker's protocols without DDS (rsu_planner.service, mpc_tracker.service):
request ids, stale answers, new runs, and hostile messages of every type (seeded, property-based)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lc_ros.config_io import ConfigError
from mpc_tracker.service import TrackerService
from mpc_tracker.settings import load_mpc_settings
from rsu_planner.service import PlannerService
from rsu_planner.settings import load_planner_settings
from vehicle_sim.parameters import load_drivers
from vehicle_sim.road import ROLE_AV
from vehicle_sim.scenario import TARGET_LANE, build_scene, load_scenario

from lc_msgs.msg import LaneChangePlan, LaneChangeRequest
from lc_ros import messages

CONFIG, DRIVERS = load_scenario(), load_drivers()
SMALL = load_planner_settings(overrides=["solver.population=20", "solver.generations=3"])  # protocol, not quality
SCENE = build_scene(CONFIG, DRIVERS)
T0_NS = messages.ns_from_seconds(SCENE.state.t)


def state_bytes(t_ns: int = T0_NS, x_shift: float = 0.0, av_lc_role: int | None = None) -> bytes:
    """The default scene at t0 as the simulator serializes it (optionally moved along the road,
    AV_LC with another role)."""
    s, p = SCENE.state, SCENE.params
    y = np.where(SCENE.lanes == TARGET_LANE, 3.5, 0.0)
    roles = SCENE.roles.copy()
    if av_lc_role is not None:
        roles[SCENE.av_lc] = av_lc_role
    columns = messages.state_columns(
        SCENE.ids, SCENE.lanes, roles, s.x + x_shift, y, np.zeros_like(s.x), s.v, s.a, s.jerk, p.length, p.width
    )
    return messages.traffic_state_cdr(t_ns, columns)


def request(request_id: int, t0: float = SCENE.state.t, vehicle_id: int = 0, target_lane: int = 0):
    return LaneChangeRequest(request_id=request_id, vehicle_id=vehicle_id, target_lane=target_lane, t0=t0)


@pytest.fixture(scope="module")
def planner():
    return PlannerService(CONFIG, SMALL, None, lambda _: None)


def test_planner_answers_with_the_request_id_and_refuses_bad_requests_at_once(planner):
    assert planner.on_state(state_bytes()) == []
    [answer] = planner.on_request(request(41))
    assert answer.plan.request_id == 41 == answer.front.request_id and answer.plan.status == LaneChangePlan.STATUS_OK
    for bad, cause in ((request(42, t0=1e300), "t0 out of range"), (request(43, target_lane=9), "unknown target")):
        [refusal] = planner.on_request(bad)
        assert refusal.plan.status == LaneChangePlan.STATUS_INVALID_INPUT and refusal.plan.request_id == bad.request_id
        assert refusal.front is None and any(cause in key for key in planner.rejections.counts)
    [other] = planner.on_request(request(44, vehicle_id=99))  # no such AV_LC in the state
    assert other.plan.status == LaneChangePlan.STATUS_INVALID_INPUT and "no AV_LC with id 99" in other.plan.reason


def test_planner_waits_for_the_state_and_forgets_an_old_run(planner):
    later = T0_NS + 10**9
    assert planner.on_request(request(50, t0=later / 1e9)) == []  # its state has not come yet
    [answer] = planner.on_state(state_bytes(later))
    assert answer.plan.request_id == 50
    # a new run: its clock starts again below the last stamp; the old run's states are gone
    planner.on_state(state_bytes(T0_NS - 2 * 10**9, x_shift=100.0))
    assert list(planner.states) == [T0_NS - 2 * 10**9]


def test_requests_for_the_same_state_share_one_plan():
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    assert service.on_request(request(1)) == [] and service.on_request(request(2)) == []
    first, second = service.on_state(state_bytes())
    assert (first.plan.request_id, second.plan.request_id) == (1, 2) and first.result is second.result
    assert first.plan.x_coeffs.tolist() == second.plan.x_coeffs.tolist() and second.front.request_id == 2


QUEUE = SMALL["requests"]
DT_NS = messages.ns_from_seconds(CONFIG["dt"])


def test_planner_queue_is_bounded_and_no_vehicle_holds_more_than_its_share():
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    for k in range(QUEUE["vehicle_share"]):  # for states that have not come
        assert service.on_request(request(k, t0=100.0 + k)) == []
    [refusal] = service.on_request(request(999, t0=50.0))  # one more for the same vehicle
    assert refusal.plan.status == LaneChangePlan.STATUS_REJECTED and "vehicle_share" in refusal.plan.reason
    for k in range(QUEUE["queue_entries"] - QUEUE["vehicle_share"]):  # one each for other vehicles
        assert service.on_request(request(1000 + k, t0=100.0, vehicle_id=50 + k)) == []
    assert len(service.queue) == QUEUE["queue_entries"]
    [full] = service.on_request(request(5000, t0=100.0, vehicle_id=7))  # a vehicle with none: evicts vehicle 0's latest
    assert full.plan.status == LaneChangePlan.STATUS_REJECTED and full.plan.request_id == QUEUE["vehicle_share"] - 1
    assert "evicted" in full.plan.reason and len(service.queue) == QUEUE["queue_entries"]
    [again] = service.on_request(request(5001, t0=101.0, vehicle_id=7))  # vehicle 0 still holds the most
    assert again.plan.request_id == QUEUE["vehicle_share"] - 2 and "evicted" in again.plan.reason
    even = PlannerService(CONFIG, SMALL, None, lambda _: None)
    for k in range(QUEUE["queue_entries"]):  # one each
        assert even.on_request(request(k, t0=100.0 + k / 100, vehicle_id=50 + k)) == []
    [latest] = even.on_request(request(6000, t0=100.0, vehicle_id=7))  # evicts the furthest ahead
    assert latest.plan.request_id == QUEUE["queue_entries"] - 1
    [full] = even.on_request(request(6001, t0=100.5, vehicle_id=50))  # it holds as many as any other
    assert full.plan.request_id == 6001 and "queue full" in full.plan.reason


def test_far_future_requests_expire_and_cannot_block_the_planner_across_runs():
    """The attack of issue 35: a queue filled with t0 = 900 000 s refused every real request,
    run after run. Before any state they wait; the first state answers them (EXPIRED); with a
    state, one is REJECTED at once; the real request is then planned."""
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    for k in range(QUEUE["queue_entries"]):
        assert service.on_request(request(k, t0=900_000.0 + k, vehicle_id=100 + k)) == []
    expired = service.on_state(state_bytes())
    assert len(expired) == QUEUE["queue_entries"] and len(service.queue) == 0
    assert {a.plan.status for a in expired} == {LaneChangePlan.STATUS_EXPIRED}
    assert "requests.horizon" in expired[0].plan.reason
    [far] = service.on_request(request(500, t0=900_000.0))
    assert far.plan.status == LaneChangePlan.STATUS_REJECTED and "past the newest traffic state" in far.plan.reason
    [ok] = service.on_request(request(501))
    assert ok.plan.status == LaneChangePlan.STATUS_OK
    # within the horizon, waiting; then a new run starts below them: too far ahead now, answered
    ahead = SCENE.state.t + QUEUE["horizon"] - 1.0
    assert service.on_request(request(502, t0=ahead, vehicle_id=5)) == []
    [gone] = service.on_state(state_bytes(T0_NS - messages.ns_from_seconds(2 * QUEUE["horizon"])))
    assert (gone.plan.request_id, gone.plan.status) == (502, LaneChangePlan.STATUS_EXPIRED)


def test_every_request_whose_state_is_gone_or_never_comes_is_answered():
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    for k in range(3):
        service.on_state(state_bytes(T0_NS + k * DT_NS))
    [old] = service.on_request(request(1, t0=SCENE.state.t - 1.0))  # before the oldest state kept
    assert old.plan.status == LaneChangePlan.STATUS_EXPIRED and "no longer kept" in old.plan.reason
    [between] = service.on_request(request(2, t0=SCENE.state.t + 0.05))  # off the states' grid
    assert between.plan.status == LaneChangePlan.STATUS_EXPIRED and "never came" in between.plan.reason
    waiting = (T0_NS + 3 * DT_NS + DT_NS // 2) / 1e9  # ahead, off the grid: waits until a later state passes it
    assert service.on_request(request(3, t0=waiting, vehicle_id=4)) == []
    assert service.on_state(state_bytes(T0_NS + 3 * DT_NS)) == []
    [passed] = service.on_state(state_bytes(T0_NS + 4 * DT_NS))
    assert (passed.plan.request_id, passed.plan.status) == (3, LaneChangePlan.STATUS_EXPIRED)
    assert len(service.queue) == 0


def test_queue_refusals_name_their_times_and_the_horizon_is_inclusive():
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    service.on_state(state_bytes())  # 300 s: the oldest and the newest
    edge = SCENE.state.t + QUEUE["horizon"]
    assert service.on_request(request(1, t0=edge)) == []  # exactly the horizon past: it waits
    [far] = service.on_request(request(2, t0=edge + 0.1))
    assert far.plan.reason == (
        f"t0 = {edge + 0.1:.6g} s is more than {QUEUE['horizon']:g} s (requests.horizon) past the newest "
        "traffic state (300.00 s)"
    )
    [old] = service.on_request(request(3, t0=299.0))
    assert old.plan.reason == "the traffic state at t0 = 299 s is no longer kept (the oldest is 300.00 s); ask again"
    service.on_state(state_bytes(T0_NS + DT_NS))
    [off] = service.on_request(request(4, t0=300.05))
    assert off.plan.reason == (
        "the traffic state at t0 = 300.05 s never came (states are kept from 300.00 s, none at this t0); ask again"
    )


def test_one_entry_takes_a_hundred_request_ids_and_refuses_the_next_naming_its_vehicle():
    MAX_IDS_PER_ENTRY = 100  # docs/PLANNER.md: 100 distinct ids per entry
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    for k in range(MAX_IDS_PER_ENTRY):
        assert service.on_request(request(k, t0=301.0, vehicle_id=7, target_lane=0)) == []
    [refused] = service.on_request(request(MAX_IDS_PER_ENTRY, t0=301.0, vehicle_id=7, target_lane=0))
    assert refused.plan.status == LaneChangePlan.STATUS_REJECTED
    assert refused.plan.reason == f"{MAX_IDS_PER_ENTRY} request ids already wait for vehicle 7 at this t0"
    assert len(service.pending) == MAX_IDS_PER_ENTRY


def test_queue_ties_go_by_arrival_and_a_full_queue_evicts_the_latest_arrival():
    """Two vehicles the state does not have (no position: a tie) at one t0 are answered in the
    order they asked; a full queue of one entry each at one t0 evicts the one that came last."""
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    for k, vehicle in enumerate((61, 60, 62)):
        assert service.on_request(request(k, vehicle_id=vehicle)) == []
    answers = service.on_state(state_bytes())
    assert [a.plan.vehicle_id for a in answers] == [61, 60, 62]
    full = PlannerService(CONFIG, SMALL, None, lambda _: None)
    for k in range(QUEUE["queue_entries"]):
        assert full.on_request(request(k, t0=320.0, vehicle_id=100 + k)) == []
    [evicted] = full.on_request(request(999, t0=320.0, vehicle_id=7))
    assert evicted.plan.request_id == QUEUE["queue_entries"] - 1 and "evicted" in evicted.plan.reason


def test_a_legitimate_request_after_a_flood_of_twenty_thousand_is_planned():
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    service.on_state(state_bytes())
    answers = []
    for k in range(20_000):  # distinct requests of one claimed vehicle, ahead within the horizon
        answers += service.on_request(request(10 + k, t0=SCENE.state.t + 0.1 * (1 + k % 90), vehicle_id=9))
    assert len(answers) + len(service.pending) == 20_000  # every refused one answered, the share waits
    assert len(service.queue) == QUEUE["vehicle_share"]
    assert {a.plan.status for a in answers} == {LaneChangePlan.STATUS_REJECTED}
    [ok] = service.on_request(request(1))
    assert ok.plan.status == LaneChangePlan.STATUS_OK


def test_a_batch_taken_at_once_puts_the_plan_before_the_floods_refusals_and_answers_as_one_at_a_time():
    """`on_requests` (the node's intake: what waits in the reader, taken at once): every request
    gets the answer it gets alone, the plan first, however many refusals came before it."""
    flood = [request(10 + k, t0=9e5 + k, vehicle_id=5000 + k) for k in range(300)]
    batched = PlannerService(CONFIG, SMALL, None, lambda _: None)
    batched.on_state(state_bytes())
    answers = batched.on_requests([*flood, request(1)])
    assert answers[0].plan.request_id == 1 and answers[0].plan.status == LaneChangePlan.STATUS_OK
    alone = PlannerService(CONFIG, SMALL, None, lambda _: None)
    alone.on_state(state_bytes())
    one_at_a_time = [a for msg in [*flood, request(1)] for a in alone.on_request(msg)]
    assert sorted((a.plan.request_id, a.plan.status, a.plan.reason) for a in answers) == sorted(
        (a.plan.request_id, a.plan.status, a.plan.reason) for a in one_at_a_time
    )
    assert len(answers) == 301 and batched.rejections.counts == alone.rejections.counts


def test_requests_taken_serialized_are_read_and_bytes_that_are_none_counted_unanswered():
    from rclpy.serialization import serialize_message

    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    service.on_state(state_bytes())
    good = bytes(serialize_message(request(1)))
    answers = service.on_serialized_requests([b"", good[:-3], good, b"\x00\x01\x00\x00" + b"\xff" * 64])
    assert [(a.plan.request_id, a.plan.status) for a in answers] == [(1, LaneChangePlan.STATUS_OK)]
    assert service.rejections.counts == {"request: not a LaneChangeRequest": 3}


def test_a_request_whose_signature_fails_is_neither_queued_nor_answered(tmp_path):
    """The node's check (`admit`) runs on each request read from its bytes, before admission."""
    from lc_ros.v2x_auth import Signer, Verifier, make_keys
    from rclpy.serialization import serialize_message

    from lc_ros import signed_messages

    make_keys(tmp_path / "keys")
    verifier, simulator = (
        Verifier.from_folder(tmp_path / "keys", 10**9),
        Signer.from_folder(tmp_path / "keys", "simulator"),
    )
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    now = round(SCENE.state.t * 1e9)

    def admit(msg) -> bool:
        return not signed_messages.rejected(msg, verifier, now, service.rejections)

    unsigned, signed = request(1), signed_messages.sign(request(2), simulator, now)
    batch = [bytes(serialize_message(unsigned)), bytes(serialize_message(signed))]
    assert service.on_serialized_requests(batch, admit) == [] and [r.request_id for r in service.pending] == [2]
    assert service.rejections.counts == {"LaneChangeRequest: unsigned": 1}
    answers = service.on_state(state_bytes())
    assert [(a.plan.request_id, a.plan.status) for a in answers] == [(2, LaneChangePlan.STATUS_OK)]


def test_a_cancel_in_a_batch_cancels_the_plan_asked_before_it():
    """A request and its cancel taken in one batch: planned, then given up, no commitment left
    (the cancel is a barrier; admitted first, it would find no plan and leave a phantom)."""
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    service.on_state(state_bytes())
    cancel = LaneChangeRequest(request_id=2, vehicle_id=0, target_lane=0, t0=SCENE.state.t, cancel=True)
    answers = {a.plan.request_id: a.plan for a in service.on_requests([request(1), cancel])}
    assert answers[1].status == LaneChangePlan.STATUS_OK
    assert (answers[2].status, answers[2].reason) == (LaneChangePlan.STATUS_CANCELLED, "given up by the vehicle")
    assert 0 not in service.commitments


def plan_msg(request_id: int, status: int = LaneChangePlan.STATUS_OK, t_start: float = 300.0, **fields):
    msg = LaneChangePlan(status=status, request_id=request_id, vehicle_id=0, t0=300.0, t_start=t_start)
    msg.t_end = t_start + 4.0
    x0 = float(SCENE.state.x[SCENE.av_lc])
    msg.x_coeffs, msg.y_coeffs = [x0, 20.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.547, -0.205, 0.0205]
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def tracker() -> TrackerService:
    return TrackerService(load_mpc_settings(), 120.0, lambda _: None, lambda _: None, 3.5)


def test_tracker_tracks_the_answer_to_the_latest_request_once():
    service = tracker()
    assert service.on_plan(plan_msg(7)) == []  # before its request: kept until the request comes
    assert service.on_state(state_bytes()) == []
    [command] = service.on_request(request(7))  # the kept plan is taken; the state at t_start is answered
    assert command.header.stamp.sec == 300 and math.isfinite(command.acceleration)
    assert service.on_state(state_bytes()) == []  # each stamp once
    assert service.on_plan(plan_msg(7, status=LaneChangePlan.STATUS_INFEASIBLE)) == []
    assert service.tracks[0].plan.request_id == 7  # the same request's answer again does not replace what is tracked
    assert service.on_plan(plan_msg(6, status=LaneChangePlan.STATUS_INVALID_INPUT)) == []  # an older request's
    assert service.tracks[0].plan.request_id == 7


def test_tracker_serves_a_second_and_third_run():
    """The tracker's answered stamps once made a second simulator run wait for ever."""
    service = tracker()
    for run in range(3):
        service.on_state(state_bytes(T0_NS - 10**9))  # each run starts again before t0
        service.on_request(request(100 + run))
        service.on_plan(plan_msg(100 + run))
        [command] = service.on_state(state_bytes())
        assert command.header.stamp.sec == 300, run
        service.on_state(state_bytes(T0_NS + 10**8))


X_SECOND = float(SCENE.state.x[SCENE.av_lc]) - 30.0  # a second lane changer 30 m behind AV_LC


def test_tracker_tracks_every_lane_changer_and_lets_an_arrived_one_go():
    """One MPC per vehicle with a plan, each command addressed to its vehicle; once the state shows
    a vehicle as an ordinary AV (the simulator gave it back to its model) its tracking ends."""
    service = tracker()
    service.on_state(two_changers_bytes(X_SECOND))
    second = plan_msg(9, vehicle_id=50)
    second.x_coeffs = [X_SECOND, 20.0, 0.0, 0.0, 0.0, 0.0]
    for msg, vehicle in ((plan_msg(8), 0), (second, 50)):
        service.on_request(request(msg.request_id, vehicle_id=vehicle))
        service.on_plan(msg)
    assert sorted(service.tracks) == [0, 50] and service.tracks[0].mpc is not service.tracks[50].mpc
    later = T0_NS + messages.ns_from_seconds(0.1)
    commands = service.on_state(two_changers_bytes(X_SECOND, later))
    assert [c.vehicle_id for c in commands] == [0, 50] and all(c.header.stamp.nanosec == 10**8 for c in commands)
    arrived = service.on_state(two_changers_bytes(X_SECOND, later + 10**8, ROLE_AV))
    assert [c.vehicle_id for c in arrived] == [0] and sorted(service.tracks) == [0]


FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64) | st.sampled_from([0.0, 300.0, 1e300, -1e300])
IDS = st.integers(0, 2**64 - 1) | st.sampled_from([0, 1, 7])


@st.composite
def hostile_request(draw):
    return LaneChangeRequest(
        request_id=draw(IDS),
        vehicle_id=draw(st.integers(0, 2**32 - 1) | st.just(0)),
        target_lane=draw(st.integers(-128, 127)),
        t0=draw(FLOATS | st.just(300.0)),
    )


@st.composite
def hostile_plan(draw):
    msg = LaneChangePlan(
        status=draw(st.integers(0, 255) | st.just(0)),
        request_id=draw(IDS),
        vehicle_id=draw(st.integers(0, 2**32 - 1) | st.just(0)),
        t0=draw(FLOATS),
        t_start=draw(FLOATS),
        t_end=draw(FLOATS),
    )
    msg.x_coeffs = draw(st.lists(FLOATS, min_size=6, max_size=6))
    msg.y_coeffs = draw(st.lists(FLOATS, min_size=6, max_size=6))
    return msg


@st.composite
def hostile_state(draw):
    good = state_bytes()
    kind = draw(st.sampled_from(["truncate", "flip", "random", "empty", "good"]))
    if kind == "truncate":
        return good[: draw(st.integers(0, len(good) - 1))]
    if kind == "flip":
        at = draw(st.integers(0, len(good) - 1))
        return good[:at] + bytes([good[at] ^ draw(st.integers(1, 255))]) + good[at + 1 :]
    if kind == "random":
        return draw(st.binary(max_size=400))
    return b"" if kind == "empty" else good


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(hostile_request(), hostile_plan(), hostile_state()), min_size=1, max_size=12))
def test_hostile_messages_never_raise_and_every_request_is_answered(messages_in):
    """Whatever arrives, nothing escapes either service, and every request is answered exactly
    once: at once, or when the state of its t0 arrives (fed at the end for every pending t0)."""
    planner_service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    tracker_service = tracker()
    asked, answered = [], []
    for msg in messages_in:
        if isinstance(msg, LaneChangeRequest):
            asked.append(msg.request_id)
            answered += [a.plan.request_id for a in planner_service.on_request(msg)]
            tracker_service.on_request(msg)
        elif isinstance(msg, LaneChangePlan):
            tracker_service.on_plan(msg)
        else:
            answered += [a.plan.request_id for a in planner_service.on_state(msg)]
            tracker_service.on_state(msg)
    for pending in list(planner_service.pending):  # their states come: each is answered
        answered += [
            a.plan.request_id for a in planner_service.on_state(state_bytes(messages.ns_from_seconds(pending.t0)))
        ]
    assert sorted(answered) == sorted(asked)


def test_a_state_of_more_than_10000_vehicles_is_refused_naming_its_size():
    n = messages.MAX_VEHICLES + 1
    zeros = np.zeros(n)
    columns = messages.state_columns(
        np.arange(n), np.zeros(n, int), np.zeros(n, int), zeros, zeros, zeros, zeros, zeros, zeros, zeros + 5, zeros + 2
    )
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    service.on_state(messages.traffic_state_cdr(T0_NS, columns))
    [refusal] = service.on_request(request(5))
    assert refusal.plan.status == LaneChangePlan.STATUS_INVALID_INPUT
    assert "10001" in refusal.plan.reason and "10000" in refusal.plan.reason, refusal.plan.reason


def replan(request_id: int, t0: float, latency: float = 0.1):
    msg = request(request_id, t0=t0)
    msg.replan, msg.latency = True, latency
    return msg


def test_receding_planner_service_replans_and_refuses_the_past():
    settings = load_planner_settings(overrides=["replan.interval=0.5", "solver.population=20", "solver.generations=3"])
    service = PlannerService(CONFIG, settings, None, lambda _: None)
    service.on_state(state_bytes())
    [first] = service.on_request(request(1))
    assert first.plan.status == LaneChangePlan.STATUS_OK and first.plan.revision == 1 and first.plan.action == "plan"
    assert first.plan.follow_after and first.front is not None
    later = T0_NS + messages.ns_from_seconds(0.5)
    for stamp in (later - messages.ns_from_seconds(0.1), later):  # the state before gives the heading rate
        service.on_state(state_bytes(stamp, x_shift=10.0))
    [again] = service.on_request(replan(2, later / 1e9))
    assert again.plan.request_id == 2 and again.plan.effective_time == pytest.approx(300.6)
    assert again.plan.status in (
        LaneChangePlan.STATUS_OK,
        LaneChangePlan.STATUS_CANCELLED,
        LaneChangePlan.STATUS_ABORTED,
    )
    assert again.result is not None and again.result.evaluations > 0  # a replan ran
    [past] = service.on_request(replan(3, SCENE.state.t))  # a state older than the last replan's
    assert past.plan.status == LaneChangePlan.STATUS_INVALID_INPUT and "not after the last one" in past.plan.reason
    with pytest.raises(ConfigError, match=r"replan\.interval"):
        load_planner_settings(overrides=["replan.interval=0.05"])


def test_tracker_waits_for_a_replan_answer_and_switches_without_a_new_mpc():
    service = tracker()
    assert service.on_state(state_bytes()) == [] and service.on_request(request(7)) == []
    [_] = service.on_plan(plan_msg(7, revision=1, follow_after=True))  # answers the state at 300.0 s
    mpc = service.tracks[0].mpc
    service.on_request(replan(8, 300.1, latency=0.1))  # its answer applies from 300.2 s
    after = T0_NS + messages.ns_from_seconds(0.1)
    assert len(service.on_state(state_bytes(after))) == 1  # 300.1: still the current plan
    waiting = T0_NS + messages.ns_from_seconds(0.2)
    assert service.on_state(state_bytes(waiting)) == []  # 300.2: needs the answer first
    new = plan_msg(8, revision=2, action="switch", follow_after=True, t_start=300.1)
    [late] = service.on_plan(new)  # the waiting state is answered with the new reference
    assert (
        late.header.stamp.nanosec == 200_000_000
        and service.tracks[0].plan.revision == 2
        and service.tracks[0].mpc is mpc
    )
    end = T0_NS + messages.ns_from_seconds(4.2)
    assert len(service.on_state(state_bytes(end))) == 1  # past t_end, still a lane changer: not settled yet
    handed_back = end + messages.ns_from_seconds(0.1)
    assert service.on_state(state_bytes(handed_back, av_lc_role=ROLE_AV)) == []  # the simulator gave it back
    assert 0 not in service.tracks


def test_validation_status_codes_are_the_messages():
    """The ROS-free status codes the simulator reads are lc_msgs/LaneChangePlan's."""
    from lc_ros import validation

    assert (validation.PLAN_STATUS_OK, validation.PLAN_STATUS_CANCELLED, validation.PLAN_STATUS_ABORTED) == (
        LaneChangePlan.STATUS_OK,
        LaneChangePlan.STATUS_CANCELLED,
        LaneChangePlan.STATUS_ABORTED,
    )


def two_changers_bytes(x_second: float, t_ns: int = T0_NS, second_role: int = messages.ROLE_AV_LC) -> bytes:
    """The default scene with a second lane changer (id 50, 20 m/s) in AV_LC's lane at x_second
    (`second_role` ROLE_AV: one that has arrived, given back to its model)."""
    s, p = SCENE.state, SCENE.params
    ids, lanes = np.append(SCENE.ids, 50), np.append(SCENE.lanes, SCENE.lanes[SCENE.av_lc])
    roles = np.append(SCENE.roles, second_role)
    y = np.where(lanes == TARGET_LANE, 3.5, 0.0)
    columns = messages.state_columns(
        ids, lanes, roles, np.append(s.x, x_second), y, np.zeros(ids.size), np.append(s.v, 20.0),
        np.append(s.a, 0.0), np.append(s.jerk, 0.0), np.append(p.length, 5.0), np.append(p.width, 1.8),
    )  # fmt: skip
    return messages.traffic_state_cdr(t_ns, columns)


def test_simultaneous_requests_are_served_in_order_each_in_the_world_the_first_committed():
    """Two lane changers ask at the same t0 for the same gap, the upstream one first: the one
    furthest along is planned first; the other, 6 m behind it, then has no plan clear of it
    (it waits and asks again), and the answer says why."""
    service = PlannerService(CONFIG, load_planner_settings(), None, lambda _: None)
    service.on_request(request(1, vehicle_id=50))
    service.on_request(request(2, vehicle_id=0))
    first, second = service.on_state(two_changers_bytes(6813.5))
    assert (first.plan.vehicle_id, first.plan.status) == (0, LaneChangePlan.STATUS_OK)
    assert (second.plan.vehicle_id, second.plan.request_id) == (50, 1)
    assert second.plan.status == LaneChangePlan.STATUS_INFEASIBLE
    assert "too close to vehicle 0 on its predicted path" in second.plan.reason
    assert list(service.commitments) == [0]


def test_a_flood_of_duplicates_takes_no_place_and_loses_nothing():
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    for _ in range(500):  # the same request again and again, before its state
        assert service.on_request(request(7)) == []
    assert len(service.queue) == 1
    for k in range(QUEUE["queue_entries"] - 1):  # the queue still has room for every other (vehicle, lane, t0)
        assert service.on_request(request(1000 + k, t0=301.0 + 0.1 * (k % 9), vehicle_id=10 + k // 9)) == []
    answers = service.on_state(state_bytes())
    assert len(answers) == 500 and {a.plan.request_id for a in answers} == {7}
    assert len({id(a.result) for a in answers}) == 1  # one plan
    [again] = service.on_request(request(7))  # after its answer: the same answer, at once
    assert again.plan is answers[0].plan
    assert len(service.queue) == QUEUE["queue_entries"] - 1


def test_a_request_for_a_vehicle_already_changing_lanes_or_into_its_own_lane_is_refused():
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    service.on_state(state_bytes())
    [planned] = service.on_request(request(1))
    assert planned.plan.status == LaneChangePlan.STATUS_OK
    commitment = service.commitments[0]
    during = 0.5 * (commitment.t_start + commitment.t_end)
    service.on_state(state_bytes(messages.ns_from_seconds(during)))
    [refused] = service.on_request(request(2, t0=during))
    assert refused.plan.status == LaneChangePlan.STATUS_INVALID_INPUT
    assert "vehicle 0 is already changing lanes" in refused.plan.reason
    [own] = service.on_request(request(3, target_lane=SCENE.lanes[SCENE.av_lc]))
    assert own.plan.status == LaneChangePlan.STATUS_INVALID_INPUT and "is in lane 1 already" in own.plan.reason


def test_a_given_up_plan_reported_as_cancelled_leaves_no_phantom_commitment():
    """A vehicle that gives its plan up says so (a cancel request): the RSU drops its commitment
    at once, so the vehicle may ask again mid-way through the old plan's times and other plans no
    longer keep clear of it. Without the report the old plan refuses it ("already changing")."""
    service = PlannerService(CONFIG, SMALL, None, lambda _: None)
    service.on_state(state_bytes())
    [planned] = service.on_request(request(1))
    assert planned.plan.status == LaneChangePlan.STATUS_OK
    commitment = service.commitments[0]
    given_up = commitment.t_start + 0.5
    during = 0.5 * (commitment.t_start + commitment.t_end)
    assert given_up < during < commitment.t_end
    [cancelled] = service.on_request(LaneChangeRequest(request_id=2, vehicle_id=0, target_lane=0, t0=given_up,
                                                       cancel=True))  # fmt: skip
    assert (cancelled.plan.status, cancelled.plan.request_id) == (LaneChangePlan.STATUS_CANCELLED, 2)
    assert cancelled.plan.reason == "given up by the vehicle" and 0 not in service.commitments
    service.on_state(state_bytes(messages.ns_from_seconds(during)))
    [again] = service.on_request(request(3, t0=during))
    assert "already changing lanes" not in again.plan.reason
    assert again.plan.status in (LaneChangePlan.STATUS_OK, LaneChangePlan.STATUS_INFEASIBLE)
    [twice] = service.on_request(LaneChangeRequest(request_id=4, vehicle_id=7, target_lane=0, t0=during, cancel=True))
    assert (twice.plan.status, twice.plan.reason) == (LaneChangePlan.STATUS_CANCELLED, "no active plan to cancel")
    [both] = service.on_request(LaneChangeRequest(request_id=5, vehicle_id=0, target_lane=0, t0=during, cancel=True,
                                                  replan=True))  # fmt: skip
    assert both.plan.status == LaneChangePlan.STATUS_INVALID_INPUT and "replan and cancel both set" in both.plan.reason
