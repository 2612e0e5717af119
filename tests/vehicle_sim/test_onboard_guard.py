"""The onboard safety layer (vehicle_sim.onboard_guard): Gipps' safe speed by hand, the lane bands, who
counts as ahead, the emergency bound, the scalar reference, the tracker applying it, and the
leader-brakes fault over a grid (experiments.fault_sweep) with every arm."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mpc_tracker.settings import load_mpc_settings
from vehicle_sim.onboard_guard import (
    GUARD_EMERGENCY,
    GUARD_NONE,
    GUARD_SAFE_SPEED,
    GuardSettings,
    band_range,
    guard_command,
    guard_command_scalar,
    safe_speed,
)

SETTINGS = GuardSettings(True, decel=6.0, leader_decel=6.0, standstill_gap=2.0, emergency_decel=9.0, step=0.1)
LANE = 3.5


def scene(gap: float, v: float, v_leader: float, y_leader: float = 0.0, a_leader: float = 0.0, heading=0.0, y=0.0):
    """Ego (index 0, front at 0) and one vehicle ahead, 5 m long, 2 m wide: the arrays guard_command takes."""
    x_front = np.array([0.0, gap + 5.0])
    return dict(
        x_front=x_front, y=np.array([y, y_leader]), heading=np.array([heading, 0.0]), v=np.array([v, v_leader]),
        a=np.array([0.0, a_leader]), length=np.array([5.0, 5.0]), width=np.array([2.0, 2.0]),
    )  # fmt: skip


def test_safe_speed_is_gipps_by_hand():
    # b = 6, tau = 0.1, s0 = 2; g = 40 m at 20 m/s behind a standing car:
    # -0.6 + sqrt(0.36 + 6 (2 * 38 - 2 + 0)) = -0.6 + sqrt(444.36)
    assert safe_speed(40.0, 20.0, 0.0, 6.0, 6.0, 0.1, 2.0) == pytest.approx(-0.6 + math.sqrt(444.36), abs=1e-12)
    # behind a car at 25 m/s, b_l = 9: 6 (2 * 18 - 2.5 + 625 / 9) = 6 * 102.944...
    assert safe_speed(20.0, 25.0, 25.0, 9.0, 6.0, 0.1, 2.0) == pytest.approx(
        -0.6 + math.sqrt(0.36 + 6 * (36 - 2.5 + 625 / 9)), abs=1e-12
    )
    # at the standstill gap, standing: 0 (it holds); nearer: 0, never negative
    assert safe_speed(2.0, 0.0, 0.0, 6.0, 6.0, 0.1, 2.0) == 0.0
    assert safe_speed(0.5, 3.0, 0.0, 6.0, 6.0, 0.1, 2.0) == 0.0


def test_lane_bands_of_a_body():
    # 2 m wide bodies, 3.5 m lanes centred on 0 (origin) and 3.5 (target): the target band from y > 0.75
    assert [tuple(map(int, band_range(y, 2.0, LANE))) for y in (0.0, 0.74, 0.76, 2.74, 2.76, 3.5)] == [
        (0, 0), (0, 0), (0, 1), (0, 1), (1, 1), (1, 1),
    ]  # fmt: skip


def test_a_standing_car_ahead_bounds_the_plan_and_holds_at_the_standstill_gap():
    far = guard_command(1.0, 0, **scene(200.0, 20.0, 0.0), lane_width=LANE, s=SETTINGS)
    assert far.kind == GUARD_NONE and far.accel == 1.0 and far.vehicle == 1
    near = guard_command(1.0, 0, **scene(37.0, 20.0, 0.0), lane_width=LANE, s=SETTINGS)
    v_safe = safe_speed(37.0, 20.0, 0.0, 6.0, 6.0, 0.1, 2.0)  # 19.61 m/s: -3.9 m/s^2 within the step
    assert near.kind == GUARD_SAFE_SPEED and near.accel == pytest.approx((v_safe - 20.0) / 0.1) and near.planned == 1.0
    assert -9.0 < near.accel < 0.0 and near.gap == pytest.approx(37.0)
    held = guard_command(0.5, 0, **scene(2.0, 0.0, 0.0), lane_width=LANE, s=SETTINGS)
    assert held.kind == GUARD_SAFE_SPEED and held.accel == 0.0  # no creeping into the car ahead
    crash = guard_command(0.0, 0, **scene(5.0, 25.0, 0.0), lane_width=LANE, s=SETTINGS)
    assert crash.kind == GUARD_EMERGENCY and crash.accel == -9.0  # never beyond the emergency bound


def test_a_braking_leader_is_assumed_to_brake_as_hard_as_it_is_seen_to():
    calm = guard_command(0.0, 0, **scene(22.0, 25.0, 25.0), lane_width=LANE, s=SETTINGS)
    braking = guard_command(0.0, 0, **scene(22.0, 25.0, 25.0, a_leader=-9.0), lane_width=LANE, s=SETTINGS)
    assert calm.kind == GUARD_NONE and braking.kind == GUARD_SAFE_SPEED and braking.accel < 0.0


def test_who_counts_as_ahead():
    # another lane, straight ahead: not its lane; behind it: never; the layer off: the plan as it is
    assert guard_command(1.0, 0, **scene(10.0, 20.0, 0.0, y_leader=LANE), lane_width=LANE, s=SETTINGS).kind == 0
    behind = scene(10.0, 20.0, 0.0)
    behind["x_front"] = np.array([0.0, -20.0])
    assert guard_command(1.0, 0, **behind, lane_width=LANE, s=SETTINGS).kind == GUARD_NONE
    off = GuardSettings(False, 6.0, 6.0, 2.0, 9.0, 0.1)
    assert guard_command(1.0, 0, **scene(5.0, 25.0, 0.0), lane_width=LANE, s=off).accel == 1.0
    # the body over the lane line counts in both lanes: a standing car in the target lane bounds it
    assert guard_command(1.0, 0, **scene(20.0, 20.0, 0.0, y_leader=LANE, y=0.9), lane_width=LANE, s=SETTINGS).kind


def test_steering_out_of_a_lane_passes_a_standing_car_beside_steering_into_one_watches_it():
    # 48 m behind a standing car in its own lane at 23 m/s: it cannot stop there at 6 m/s^2
    straight = scene(48.0, 23.0, 0.0, y=1.5)
    assert guard_command(1.0, 0, **straight, lane_width=LANE, s=SETTINGS).kind == GUARD_SAFE_SPEED
    # moving sideways at 23 sin(0.06) = 1.38 m/s it is out of that lane (y > 2.75) long before it gets there
    out = scene(48.0, 23.0, 0.0, y=1.5, heading=0.06)
    assert guard_command(1.0, 0, **out, lane_width=LANE, s=SETTINGS).kind == GUARD_NONE
    # the same car standing in the lane it steers into: watched before its body is over the line
    into = scene(48.0, 23.0, 0.0, y=0.0, y_leader=LANE, heading=0.06)
    assert guard_command(1.0, 0, **into, lane_width=LANE, s=SETTINGS).kind == GUARD_SAFE_SPEED
    # steering back out of the target lane (an abort): that lane's standing car no longer bounds it
    back = scene(48.0, 23.0, 0.0, y=1.0, y_leader=LANE, heading=-0.06)
    assert guard_command(1.0, 0, **back, lane_width=LANE, s=SETTINGS).kind == GUARD_NONE


def test_the_vectorised_layer_equals_its_scalar_reference():
    rng = np.random.default_rng(5)
    acted = 0
    for _ in range(300):
        n = int(rng.integers(2, 9))
        arrays = dict(
            x_front=rng.uniform(-60, 120, n), y=rng.choice([0.0, LANE, 2 * LANE], n) + rng.uniform(-1.5, 1.5, n),
            heading=rng.uniform(-0.1, 0.1, n), v=rng.uniform(0, 35, n), a=rng.uniform(-9, 2, n),
            length=rng.uniform(4, 12, n), width=rng.uniform(1.6, 2.6, n),
        )  # fmt: skip
        settings = GuardSettings(True, *rng.uniform([2, 2, 0, 6], [9, 9, 4, 10]), 0.1)
        accel = float(rng.uniform(-3, 3))
        vector = guard_command(accel, 0, **arrays, lane_width=LANE, s=settings)
        scalar = guard_command_scalar(accel, 0, *arrays.values(), LANE, settings)
        assert (vector.kind, vector.vehicle) == (scalar.kind, scalar.vehicle)
        assert vector.accel == pytest.approx(scalar.accel, abs=1e-9) and vector.gap == pytest.approx(scalar.gap)
        acted += vector.acted
    assert 30 < acted < 270  # both sides of the bound drawn


def test_the_tracker_records_what_the_layer_did():
    from mpc_tracker.service import TrackerService
    from rsu_planner.quintic import quintic_coefficients

    from lc_msgs.msg import LaneChangePlan, LaneChangeRequest
    from lc_ros import messages

    tracker = TrackerService(load_mpc_settings(), 120.0, lambda _: None, lambda _: None, LANE)
    tracker.on_request(LaneChangeRequest(request_id=7, vehicle_id=0, target_lane=0, t0=10.0))
    plan = LaneChangePlan(request_id=7, vehicle_id=0, status=0, t0=10.0, t_start=10.0, t_end=14.0)
    plan.x_coeffs = list(quintic_coefficients(0.0, 20.0, 0.0, 88.0, 24.0, 0.0, 4.0))
    plan.y_coeffs = list(quintic_coefficients(0.0, 0.0, 0.0, LANE, 0.0, 0.0, 4.0))
    tracker.on_plan(plan)

    def state(gap_to_standing_car: float) -> bytes:
        columns = messages.state_columns(
            ids=[0, 1000], lanes=[1, 1], roles=[messages.ROLE_AV_LC, 3], x_front=[0.0, gap_to_standing_car + 5.0],
            y=[0.0, 0.0], heading=[0.0, 0.0], v=[20.0, 0.0], a=[0.0, 0.0], jerk=[0.0, 0.0], length=[5.0, 5.0],
            width=[2.0, 2.0],
        )  # fmt: skip
        return messages.traffic_state_cdr(messages.ns_from_seconds(10.0), columns)

    (free,) = tracker.on_state(state(500.0))
    assert free.guard == 0 and free.acceleration == free.planned_acceleration
    tracker = TrackerService(load_mpc_settings(), 120.0, lambda _: None, lambda _: None, LANE)
    tracker.on_request(LaneChangeRequest(request_id=7, vehicle_id=0, target_lane=0, t0=10.0))
    tracker.on_plan(plan)
    (bounded,) = tracker.on_state(state(37.0))
    assert bounded.guard == GUARD_SAFE_SPEED and bounded.guard_vehicle_id == 1000
    assert bounded.guard_gap == pytest.approx(37.0) and bounded.acceleration < 0.0 < bounded.planned_acceleration + 1


def test_faults_over_a_grid_no_avoidable_collision():
    """The issue's sweep: vehicle 10 brakes at 3-9 m/s^2 from 0-2.5 s after t_start for 1 s up to
    a standstill, a broken-down car appears ahead of the gap, the vehicle ahead in AV_LC's own
    lane brakes to a standstill as the lane change begins; every arm, the layer on: no
    AV_LC collision where a 0.5 s / 6 m/s^2 driver stops short, never beyond the emergency bound;
    without the layer the same cases end in AV_LC's collision."""
    from paretolane.config.inputs import Inputs
    from paretolane.config.modes import mode_overrides
    from paretolane.experiments.common import QUICK_SOLVER
    from paretolane.experiments.fault_sweep import STANDSTILL, reference_avoids, sweep_case
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import load_scenario

    drivers_overrides, planner_overrides = mode_overrides("realistic")
    inputs = Inputs(load_scenario(), load_drivers(None, drivers_overrides),
                    load_planner_settings(None, [*planner_overrides, *QUICK_SOLVER]))  # fmt: skip
    # the reference driver by hand: 30 m behind a car at 25 m/s that stops at 9 m/s^2 (34.7 m);
    # it runs 12.5 m, then brakes 52.1 m: 64.6 - 34.7 = 29.9 m < 30 m: it stops short; at 29 m it does not
    assert reference_avoids(30.0, 25.0, 25.0, 9.0, 60.0) and not reference_avoids(29.0, 25.0, 25.0, 9.0, 60.0)
    # a standing car 60 m ahead at 24 m/s: 12 + 48 = 60 m: just not; 61 m: just
    assert reference_avoids(61.0, 24.0, 0.0, 0.0, 0.0) and not reference_avoids(59.9, 24.0, 0.0, 0.0, 0.0)
    leader_brakes = [
        dict(decel=3.0, onset=0.0, duration=1.0),
        dict(decel=9.0, onset=0.0, duration=STANDSTILL),
        dict(decel=6.0, onset=2.5, duration=STANDSTILL),
        dict(decel=7.5, onset=1.0, duration=4.0),
    ]
    stopped = [dict(gap=75.0, onset=0.0), dict(gap=90.0, onset=2.5)]
    cases = [("leader_brakes", c) for c in leader_brakes] + [("stopped_ahead", c) for c in stopped]
    cases.append(("origin_leader_brakes", dict(gap=30.0, decel=9.0, onset=0.0, duration=STANDSTILL)))
    without = [("leader_brakes", dict(decel=8.0, onset=0.5, duration=STANDSTILL)), ("stopped_ahead", stopped[0])]
    for guard, chosen in ((True, cases), (False, without)):  # fmt: skip
        mpc = load_mpc_settings(overrides=[f"guard.enabled={str(guard).lower()}"])
        base = {"config": inputs.scenario, "drivers": inputs.drivers, "settings": inputs.planner, "mpc": mpc}
        for case in chosen:
            rows = sweep_case({**base, "case": case})["rows"]
            assert {r[3] for r in rows} == {"plan_once", "plan_once_follow", "receding"}
            for fault, what, avoidable, arm, _, av_lc_collisions, min_accel, _, _ in rows:
                assert avoidable, f"{fault} {what}: avoidable by the reference driver"
                if guard:
                    assert av_lc_collisions == 0, f"{fault} {what} {arm}: AV_LC collided"
                    assert float(min_accel) >= -9.0 - 1e-9
                else:
                    assert av_lc_collisions > 0, f"{fault} {what} {arm}: without the layer AV_LC runs into it"


def test_the_guard_codes_are_the_messages():
    from lc_msgs.msg import ControlCommand

    assert (GUARD_NONE, GUARD_SAFE_SPEED, GUARD_EMERGENCY) == (
        ControlCommand.GUARD_NONE, ControlCommand.GUARD_SAFE_SPEED, ControlCommand.GUARD_EMERGENCY,
    )  # fmt: skip


def both(accel, arrays, settings=SETTINGS):
    """The vectorised layer and its scalar reference on one scene: they must agree."""
    vector = guard_command(accel, 0, **arrays, lane_width=LANE, s=settings)
    scalar = guard_command_scalar(accel, 0, *arrays.values(), LANE, settings)
    assert (vector.kind, vector.vehicle, vector.accel) == (scalar.kind, scalar.vehicle, pytest.approx(scalar.accel))
    return vector


def test_the_bounds_edges_alongside_and_ties():
    # nobody ahead: the sentinel -1, no gap
    alone = both(1.0, scene(10.0, 20.0, 0.0, y_leader=2 * LANE))
    assert alone.kind == GUARD_NONE and alone.vehicle == -1 and alone.gap == math.inf
    # a command exactly at the bound passes as it is; a bound exactly at -9 m/s^2 is the safe speed's
    bound = (safe_speed(37.0, 20.0, 0.0, 6.0, 6.0, 0.1, 2.0) - 20.0) / 0.1
    assert both(bound, scene(37.0, 20.0, 0.0)).kind == GUARD_NONE
    slow = GuardSettings(True, 6.0, 6.0, 2.0, 9.0, step=0.5)
    at_limit = both(0.0, scene(2.0, 4.5, 0.0), slow)  # v_safe 0 at the standstill gap: (0 - 4.5) / 0.5 = -9
    assert at_limit.kind == GUARD_SAFE_SPEED and at_limit.accel == -9.0
    # a vehicle exactly alongside (the same front x) is not ahead; one overlapping it from ahead is
    beside = scene(-5.0, 20.0, 20.0)
    assert both(1.0, beside).kind == GUARD_NONE
    # overlapping from ahead while it steers out of that lane: it counts until its body is out now
    # (no time to reach it), though 1 m more of it would take the body out at this heading
    over = scene(-0.5, 20.0, 0.0, y=2.74, heading=0.1)
    assert both(1.0, over).kind == GUARD_EMERGENCY
    # two vehicles ahead with the same safe speed: the first of them bounds it
    tie = scene(30.0, 20.0, 0.0)
    tie = {k: np.append(v, v[1]) for k, v in tie.items()}
    tie["y"][2] = 0.2
    assert both(1.0, tie).vehicle == 1


def test_a_slow_car_reaches_the_car_ahead_later_and_steers_further_meanwhile():
    # 0.5 m/s, 2.1 m behind a standing car, steering at 0.5 rad: in the 4.2 s it takes to get there
    # it moves 1.0 m sideways, out of that lane: no bound (at a 1.9 s reach it would still be in it)
    crawl = scene(2.1, 0.5, 0.0, y=2.0, heading=0.5)
    assert both(1.0, crawl).kind == GUARD_NONE
    assert both(1.0, scene(2.1, 0.5, 0.0, y=2.0)).kind == GUARD_SAFE_SPEED  # straight on: it counts


@pytest.mark.parametrize(
    "case",
    [
        ("stopped_ahead", dict(gap=30.0, onset=0.5)),
        ("stopped_ahead", dict(gap=45.0, onset=0.5)),
        ("origin_leader_brakes", dict(gap=10.0, decel=6.0, onset=0.0, duration=60.0)),
    ],
)
def test_a_car_stopped_half_across_the_line_stands_and_the_run_goes_on(case):
    """The layer stops AV_LC before it has crossed (a wreck too close, unavoidable); it is
    never handed back unsettled, so it stands tracked while the follower stops behind it. The
    plant's braking used to leave it at 1e-168 m/s, at which the follower's LCM rate was NaN and
    the run stopped ("non-finite jerk for vehicle 11"); a car that slow stands."""
    from paretolane.experiments.common import QUICK_SOLVER
    from paretolane.experiments.fault_sweep import sweep_case
    from rsu_planner.settings import load_planner_settings, prediction_overrides
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import load_scenario

    drivers = load_drivers()
    settings = load_planner_settings(overrides=[*prediction_overrides(drivers), *QUICK_SOLVER])
    base = {"config": load_scenario(), "drivers": drivers, "settings": settings, "mpc": load_mpc_settings()}
    rows = sweep_case({**base, "case": case})["rows"]
    assert {r[3] for r in rows} == {"plan_once", "plan_once_follow", "receding"}
    assert all(float(r[6]) >= -9.0 - 1e-9 for r in rows)


def test_a_plant_slower_than_standstill_speed_stands():
    from vehicle_sim import bicycle

    slowing = bicycle.step(np.array([0.0, 0.0, 0.0, 1.5e-6]), -1e-5, 0.0, 2.8, 0.1)  # 1.5e-6 - 1e-6 m/s
    assert slowing[3] == 0.0 and slowing[0] == pytest.approx(1.5e-7 - 0.5e-7)
    moving = bicycle.step(np.array([0.0, 0.0, 0.0, 3e-6]), -1e-5, 0.0, 2.8, 0.1)
    assert moving[3] == pytest.approx(2e-6, abs=1e-15)
