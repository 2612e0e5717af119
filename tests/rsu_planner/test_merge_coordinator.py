"""The RSU at a lane drop (rsu_planner.merge_coordinator) on hand-made traffic states: which request
of a batch is planned and which HELD, the advice that goes with an OK plan, and every input that
is not a batch (a cancel, a late request, a vehicle that left, a broken state) answered clearly."""

from __future__ import annotations

import pytest
from rsu_planner.merge_advice import INVITE, NOT_AV, GapAdvice
from rsu_planner.merge_coordinator import ADVICE_STATUS, Advice, MergeCoordinator, MergeSettings, advice_from_message
from rsu_planner.service import PlannerService
from rsu_planner.settings import load_planner_settings
from vehicle_sim.road import ORIGIN_LANE, ROLE_AV, ROLE_AV_LC, ROLE_HV, TARGET_LANE
from vehicle_sim.scenario import load_scenario

from lc_msgs.msg import LaneChangePlan, LaneChangeRequest
from lc_ros import messages

T0 = 50.0
LANE_Y = {ORIGIN_LANE: 0.0, TARGET_LANE: 3.5}  # the work zone's frame: the closing lane at y = 0


# the planner as the work zone sets it (workzone.yaml's coordination.planner_overrides): slow starts allowed
ZONE_PLANNER = ["decisions.v_end=[5.0, 30.0]", "constraints.v_min=0.0", "selection_radius=300.0"]


def coordinator(order="zipper"):
    settings = load_planner_settings(overrides=[*ZONE_PLANNER, f"merge.order={order}"])
    service = PlannerService(load_scenario(overrides=["lane_change.lane_width=3.5"]), settings, None, lambda _: None)
    return MergeCoordinator(service, MergeSettings.of(settings))


def state(rows, t=T0) -> bytes:
    """rows: (id, lane, role, x_front, v); every vehicle 5 m x 1.8 m, heading along the road."""
    ids, lanes, roles, x, v = zip(*rows, strict=True)
    n = len(ids)
    columns = messages.state_columns(ids, lanes, roles, x, [LANE_Y[lane] for lane in lanes], [0.0] * n, v, [0.0] * n,
                                     [0.0] * n, [5.0] * n, [1.8] * n)  # fmt: skip
    return messages.traffic_state_cdr(messages.ns_from_seconds(t), columns)


def request(request_id, vehicle, t=T0, cancel=False):
    msg = LaneChangeRequest(request_id=request_id, vehicle_id=vehicle, target_lane=TARGET_LANE, t0=t, cancel=cancel)
    msg.header.stamp = messages.stamp(messages.ns_from_seconds(t))
    return msg


# the open lane: 1 at 225 m and 2 at 150 m, 20 m/s (net gap 70 m: one changer at 5 + 2 + 1.6 x 20 = 39 m);
# AVs 11 and 12 beside that gap in the closing lane
OPEN_LANE = [(1, TARGET_LANE, ROLE_HV, 225.0, 20.0), (2, TARGET_LANE, ROLE_AV, 150.0, 20.0)]
CHANGERS = [(11, ORIGIN_LANE, ROLE_AV_LC, 200.0, 20.0), (12, ORIGIN_LANE, ROLE_AV_LC, 190.0, 20.0)]
TWO_BESIDE_ONE_GAP = [*OPEN_LANE, *CHANGERS]


def by_request(answers):
    return {answer.plan.request_id: answer.plan for answer in answers}


def test_two_avs_beside_one_gap_the_front_one_is_planned_the_other_held_and_the_plan_comes_with_advice():
    rsu = coordinator()
    assert rsu.on_requests([request(1, 12), request(2, 11)]) == []  # they wait for their state
    answers, advice = rsu.on_state(state(TWO_BESIDE_ONE_GAP))
    plans = by_request(answers)
    assert set(plans) == {1, 2}
    held = plans[1]
    assert (held.status, held.vehicle_id, held.t0) == (LaneChangePlan.STATUS_HELD, 12, T0)
    assert held.reason.startswith("merge order zipper: its slot is gap 2, behind the gap beside it (1)")
    assert plans[2].status == LaneChangePlan.STATUS_OK, plans[2].reason  # 11 is planned into the gap beside it
    [one] = advice
    # its follower, AV 2, is invited (planner.yaml's merge section: 1.6 s, 2 m, until t_end + 2 s), braking
    # no harder for it than the plan lets its followers brake
    assert (one.request_id, one.advice.status, one.advice.changer, one.advice.vehicle) == (2, INVITE, 11, 2)
    assert (one.advice.time_headway, one.advice.space_headway, one.advice.until) == (1.6, 2.0, plans[2].t_end + 2.0)
    assert one.advice.max_decel == load_planner_settings()["constraints"]["follower_decel_max"]
    assert rsu.waiting == []


def test_fifo_plans_both_and_a_human_follower_is_not_invited():
    rsu = coordinator("fifo")
    rows = [(1, TARGET_LANE, ROLE_HV, 225.0, 20.0), (2, TARGET_LANE, ROLE_HV, 150.0, 20.0), *TWO_BESIDE_ONE_GAP[2:]]
    rsu.on_requests([request(1, 12), request(2, 11)])
    answers, advice = rsu.on_state(state(rows))
    assert LaneChangePlan.STATUS_HELD not in {plan.status for plan in by_request(answers).values()}
    ok = [plan for plan in by_request(answers).values() if plan.status == LaneChangePlan.STATUS_OK]
    assert ok and len(advice) == len(ok)
    assert {one.advice.status for one in advice} == {NOT_AV}  # humans stay uncontrolled


def test_a_changer_already_on_a_plan_holds_the_gap_beside_it():
    """11 is a lane changer that asks nothing (its plan is active): 12, beside the same gap, is held."""
    rsu = coordinator()
    rsu.on_requests([request(1, 12)])
    answers, advice = rsu.on_state(state(TWO_BESIDE_ONE_GAP))
    [plan] = answers
    assert (plan.plan.status, plan.plan.vehicle_id) == (LaneChangePlan.STATUS_HELD, 12)
    assert advice == []
    rows = [row if row[0] != 11 else (11, ORIGIN_LANE, ROLE_AV, 200.0, 20.0) for row in TWO_BESIDE_ONE_GAP]
    rsu.on_requests([request(2, 12, t=T0 + 0.1)])  # 11 an ordinary AV now: the gap is free
    answers, _ = rsu.on_state(state(rows, t=T0 + 0.1))
    assert by_request(answers)[2].status != LaneChangePlan.STATUS_HELD


def test_a_request_for_a_vehicle_that_left_or_is_already_over_gets_the_planners_refusal():
    rsu = coordinator()
    rsu.on_requests([request(1, 99), request(2, 1)])  # 99: not in the state; 1: in the open lane already
    answers, advice = rsu.on_state(state(TWO_BESIDE_ONE_GAP))
    plans = by_request(answers)
    assert {plan.status for plan in plans.values()} == {LaneChangePlan.STATUS_INVALID_INPUT}
    assert plans[1].reason == "no AV_LC with id 99 in the traffic state"
    assert "lane 0 already" in plans[2].reason, plans[2].reason
    assert advice == []


def test_a_cancel_and_a_request_late_for_its_state_go_to_the_planner_at_once():
    rsu = coordinator()
    rsu.on_state(state(TWO_BESIDE_ONE_GAP))  # the newest state: T0
    [cancel] = rsu.on_requests([request(1, 11, cancel=True)])
    assert (cancel.plan.status, cancel.plan.reason) == (LaneChangePlan.STATUS_CANCELLED, "no active plan to cancel")
    # the lockstep's cancel: made at the coming step, before its state (the simulator waits for the answer)
    [cancel] = rsu.on_requests([request(3, 12, t=T0 + 0.1, cancel=True)])
    assert (cancel.plan.request_id, cancel.plan.status) == (3, LaneChangePlan.STATUS_CANCELLED)
    late = rsu.on_requests([request(2, 11)])  # t0 = T0: its state has been read without it
    assert [answer.plan.request_id for answer in late] == [2]
    assert late[0].plan.status in (LaneChangePlan.STATUS_OK, LaneChangePlan.STATUS_INFEASIBLE)
    assert rsu.waiting == []


def test_a_request_for_a_later_state_waits_and_a_broken_state_answers_the_waiting_ones():
    rsu = coordinator()
    rsu.on_requests([request(1, 11, t=T0 + 1.0)])
    assert rsu.on_state(state(TWO_BESIDE_ONE_GAP)) == ([], [])  # (not its state)
    assert [m.request_id for m in rsu.waiting] == [1]
    broken = bytearray(state(TWO_BESIDE_ONE_GAP, t=T0 + 1.0))
    broken[-60:] = b"\xff" * 60  # (a vehicle's floats: NaN)
    answers, advice = rsu.on_state(bytes(broken))
    assert [(a.plan.request_id, a.plan.status) for a in answers] == [(1, LaneChangePlan.STATUS_INVALID_INPUT)]
    assert advice == [] and rsu.waiting == []


@pytest.mark.parametrize("status", sorted(ADVICE_STATUS))
def test_the_advice_message_carries_every_status_and_its_fields(status):
    vehicle = None if status not in (INVITE, NOT_AV) else 7
    advice = Advice(5, messages.ns_from_seconds(12.3), GapAdvice(status, 3, vehicle, 1.6, 2.0, 20.5, 3.0))
    assert advice_from_message(advice.message()) == advice
    msg = advice.message()
    msg.status = 200
    with pytest.raises(ValueError, match="merge advice status 200"):
        advice_from_message(msg)


def test_beyond_the_planners_queue_size_a_request_goes_to_the_planner_unsequenced():
    """With room for one waiting request, 11's goes to the planner as it comes (first come, first
    served): 12, sequenced alone, finds 11 holding the gap beside them both and is held."""
    settings = load_planner_settings(overrides=[*ZONE_PLANNER, "merge.order=zipper", "requests.queue_entries=1"])
    service = PlannerService(load_scenario(overrides=["lane_change.lane_width=3.5"]), settings, None, lambda _: None)
    rsu = MergeCoordinator(service, MergeSettings.of(settings))
    rows = [*OPEN_LANE, (12, ORIGIN_LANE, ROLE_AV_LC, 200.0, 20.0), (11, ORIGIN_LANE, ROLE_AV_LC, 190.0, 20.0)]
    rsu.on_requests([request(1, 12), request(2, 11)])
    assert [m.request_id for m in rsu.waiting] == [1]
    plans = by_request(rsu.on_state(state(rows))[0])
    assert plans[1].status == LaneChangePlan.STATUS_HELD and plans[2].status != LaneChangePlan.STATUS_HELD
    zipper = coordinator()  # (room for every request: 12, the front one, gets the gap, 11 waits)
    zipper.on_requests([request(1, 12), request(2, 11)])
    plans = by_request(zipper.on_state(state(rows))[0])
    assert plans[2].status == LaneChangePlan.STATUS_HELD and plans[1].status != LaneChangePlan.STATUS_HELD


def test_a_malformed_request_is_refused_at_once_not_sequenced():
    rsu = coordinator()
    bad = request(1, 11)
    bad.target_lane = 7
    [answer] = rsu.on_requests([bad])
    assert answer.plan.status == LaneChangePlan.STATUS_INVALID_INPUT and "target_lane" in answer.plan.reason
    assert rsu.waiting == []


def test_a_lane_changer_already_in_the_open_lane_is_an_av_to_invite():
    """2, the follower, is a changer whose own plan just took it over (still a lane changer in the state)."""
    rsu = coordinator()
    rows = [(1, TARGET_LANE, ROLE_HV, 225.0, 20.0), (2, TARGET_LANE, ROLE_AV_LC, 150.0, 20.0), CHANGERS[0]]
    rsu.on_requests([request(1, 11)])
    answers, advice = rsu.on_state(state(rows))
    assert by_request(answers)[1].status == LaneChangePlan.STATUS_OK
    assert [(one.advice.status, one.advice.vehicle) for one in advice] == [(INVITE, 2)]
