"""Committed plans of other vehicles in the prediction: collision check, the gap's order, stage 1."""

from __future__ import annotations

import numpy as np
import pytest
from rsu_planner.commitments import commitment_from_evaluation, on_grid
from rsu_planner.evaluation import CONSTRAINT_NAMES, evaluate
from rsu_planner.planner import STATUS_INFEASIBLE, STATUS_OK, plan
from rsu_planner.settings import load_planner_settings, prediction_overrides
from rsu_planner.state import planning_state
from test_planner import _assert_equals_scalar_reference as assert_equals_scalar_reference
from vehicle_sim.parameters import load_drivers
from vehicle_sim.road import ORIGIN_LANE, ROLE_AV_LC, ROLE_HV, ROLE_OBSTACLE, TARGET_LANE
from vehicle_sim.scenario import build_scene, load_scenario, scene_from_vehicles

DRIVERS = load_drivers()
SETTINGS = load_planner_settings(overrides=prediction_overrides(DRIVERS))
CONFIG = load_scenario()
SECOND = 50  # the second lane changer's id (AV_LC, id 0, is at 6819.7 m, 20 m/s; its gap 10/11)


@pytest.fixture(scope="module")
def scene():
    return build_scene(CONFIG, DRIVERS)


def two_changers(scene, x_second: float):
    """The default scene with a second AV in AV_LC's lane at x_second (m), 20 m/s; a function of
    the id to plan for, giving that vehicle's Scene."""
    s = scene.state

    def add(values, value):
        return np.append(values, value)

    arrays = (
        add(scene.ids, SECOND),
        add(scene.lanes, ORIGIN_LANE),
        add(scene.roles, ROLE_AV_LC),
        add(s.x, x_second),
        add(s.v, 20.0),
        add(s.a, 0.0),
        add(s.jerk, 0.0),
        add(scene.params.length, 5.0),
        add(scene.params.width, 1.8),
    )
    return lambda vehicle: scene_from_vehicles(s.t, *arrays, vehicle, TARGET_LANE, DRIVERS)


def committed_plan(scene_of, vehicle: int):
    state = planning_state(scene_of(vehicle), CONFIG, SETTINGS)
    result = plan(state, SETTINGS)
    assert result.status == STATUS_OK
    ev = evaluate(state, result.selected.decisions[None, :], SETTINGS)
    return commitment_from_evaluation(state, ev, 0, revision=1)


def test_a_plan_that_conflicts_with_a_committed_one_is_infeasible_and_names_it(scene):
    """The second vehicle, 6 m behind AV_LC in the same gap: alone it has a plan; with AV_LC's
    plan committed that plan runs into AV_LC, and no plan is left: it waits (asks again later)."""
    scene_of = two_changers(scene, 6813.5)
    first = committed_plan(scene_of, 0)
    alone = plan(planning_state(scene_of(SECOND), CONFIG, SETTINGS), SETTINGS)
    assert alone.status == STATUS_OK
    state = planning_state(scene_of(SECOND), CONFIG, SETTINGS, (first,))
    assert [(c.vehicle_id, c.joins_gap) for c in state.committed] == [(0, True)]
    g = evaluate(state, alone.selected.decisions[None, :], SETTINGS).constraints[0]
    assert [name for name, value in zip(CONSTRAINT_NAMES, g, strict=True) if value > 0] == ["collision_committed"]
    result = plan(state, SETTINGS)
    assert result.status == STATUS_INFEASIBLE
    assert "too close to vehicle 0 on its predicted path" in result.reason


def test_the_second_plan_keeps_clear_of_the_first_and_its_follower_follows_the_rearmost(scene):
    """The second vehicle 10 m ahead of AV_LC in the same gap, planned after it: it merges ahead
    of AV_LC, clear of it; the gap's first follower follows the rearmost vehicle in the gap."""
    scene_of = two_changers(scene, 6830.0)
    first = committed_plan(scene_of, 0)
    state = planning_state(scene_of(SECOND), CONFIG, SETTINGS, (first,))
    result = plan(state, SETTINGS)
    assert result.status == STATUS_OK
    ev = evaluate(state, result.selected.decisions[None, :], SETTINGS)
    assert ev.constraints[0, CONSTRAINT_NAMES.index("collision_committed")] <= 0
    track = state.committed[0]
    k = np.arange(state.steps + 1)
    inserted = k >= ev.followers.k_insert[0]
    present = k >= track.k_insert
    expected = np.minimum(
        np.minimum(state.leader.x, np.where(present, track.x, np.inf)), np.where(inserted, ev.motion.x[0], np.inf)
    )
    assert np.array_equal(ev.followers.leader_x[0], expected)
    assert np.array_equal(expected[present], track.x[present])  # AV_LC, behind it, leads the follower
    # where the gap holds both, the second ends ahead of AV_LC by more than a car length
    both = present & inserted
    assert np.all(ev.motion.x[0, both] - track.x[both] > track.length)


def test_stage_one_follows_a_committed_vehicle_ahead_in_its_lane(scene):
    """AV_LC, 10 m behind the second vehicle whose plan is committed: its stage 1 is IDM behind
    that vehicle until it leaves the lane (never closer than the jam distance), then the obstacle."""
    scene_of = two_changers(scene, 6830.0)
    second = committed_plan(scene_of, SECOND)
    alone = planning_state(scene_of(0), CONFIG, SETTINGS)
    state = planning_state(scene_of(0), CONFIG, SETTINGS, (second,))
    track = state.committed[0]
    in_lane = np.abs(track.y) < 0.5 * state.lane_width
    assert in_lane[0] and not in_lane[-1]
    gap = track.x - track.length - state.stage1.x
    assert np.all(gap[in_lane] > DRIVERS["av"]["jam_distance"] - 1e-6)
    assert not np.array_equal(state.stage1.x, alone.stage1.x)
    # once it has left, the stage-1 leader is the stopped vehicle again
    assert state.stage1_leader_x[-1] - state.stage1_leader_length == pytest.approx(
        alone.stage1_leader_x[-1] - alone.stage1_leader_length
    )


@pytest.mark.parametrize("x_second", [6830.0, 6813.5])
def test_evaluation_with_commitments_equals_the_scalar_reference(scene, x_second):
    scene_of = two_changers(scene, x_second)
    first = committed_plan(scene_of, 0)
    state = planning_state(scene_of(SECOND), CONFIG, SETTINGS, (first,))
    # atol 1e-7 m: where two turned ellipses overlap, the depth's Newton steps amplify rounding (to ~1e-8 m)
    assert_equals_scalar_reference(state, SETTINGS, (0, 3, 20, -5), (3, 6, 28, 10), atol=1e-7)


def test_a_commitment_on_another_grid_and_frame(scene):
    """Road y back to the planner's frame; the opposite direction mirrors it; later samples
    hold the last speed; the insertion step rounds up onto the grid."""
    scene_of = two_changers(scene, 6830.0)
    state = planning_state(scene_of(0), CONFIG, SETTINGS)
    ev = evaluate(state, np.array([[1.0, 4.0, 24.0, 2.0]]), SETTINGS)
    c = commitment_from_evaluation(state, ev, 0, revision=3)
    assert c.t_start == pytest.approx(state.t0 + 1.0) and c.t_insert == pytest.approx(state.t0 + 1.0)
    same = on_grid(c, state.times, (ORIGIN_LANE, TARGET_LANE), state.lane_width, state.leader.x, state.leader.x - 1e3)
    assert np.allclose(same.y, ev.motion.y[0]) and np.allclose(same.x, ev.motion.x[0])
    assert same.k_insert == 10 and same.joins_gap
    mirrored = on_grid(c, state.times, (TARGET_LANE, ORIGIN_LANE), state.lane_width, state.leader.x, state.leader.x)
    assert np.allclose(mirrored.y, state.lane_width - ev.motion.y[0]) and not mirrored.joins_gap
    later = state.times + 0.05 + 2.0
    shifted = on_grid(c, later, (ORIGIN_LANE, TARGET_LANE), state.lane_width, state.leader.x, state.leader.x)
    assert shifted.k_insert == 0
    assert shifted.x[-1] == pytest.approx(ev.motion.x[0, -1] + ev.motion.vx[0, -1] * 2.05)
    assert c.merging_at(state.t0 + 2.0) and not c.merging_at(state.t0 + 0.5)


def test_traffic_ahead_in_its_lane_leads_stage_one_and_is_kept_clear_of(scene):
    """A slow car 30 m ahead of AV_LC in its lane (a queue before a closure): AV_LC's stage 1
    follows it, it follows the stopped vehicles, and it is in AV_LC's collision check."""
    s = scene.state
    i = scene.av_lc
    arrays = [
        np.append(q, value)
        for q, value in (
            (scene.ids, 60), (scene.lanes, ORIGIN_LANE), (scene.roles, ROLE_HV), (s.x, s.x[i] + 30.0),
            (s.v, 10.0), (s.a, 0.0), (s.jerk, 0.0), (scene.params.length, 5.0), (scene.params.width, 1.8),
        )
    ]  # fmt: skip
    with_car = scene_from_vehicles(s.t, *arrays, 0, TARGET_LANE, DRIVERS)
    car = int(np.flatnonzero(with_car.ids == 60)[0])
    assert with_car.leader[with_car.av_lc] == car and with_car.roles[with_car.leader[car]] == ROLE_OBSTACLE
    state = planning_state(with_car, CONFIG, SETTINGS)
    [keeper] = state.committed
    assert keeper.vehicle_id == 60 and keeper.lane_keeper and not keeper.joins_gap
    gap = keeper.x - keeper.length - state.stage1.x
    assert gap.min() > 0 and state.stage1_leader_x[0] == pytest.approx(s.x[i] + 30.0)
    # a fast lane change runs into it; a slower one, starting at once, stays clear
    g = evaluate(state, np.array([[2.0, 3.0, 30.0, 15.0], [0.0, 3.0, 25.0, 0.0]]), SETTINGS).constraints
    clearance = g[:, CONSTRAINT_NAMES.index("collision_committed")]
    assert clearance[0] > 1.0 and clearance[1] < 0.0


def test_the_gap_leader_reacts_to_a_commitment_entering_ahead_of_it(scene):
    """The second vehicle 30 m behind AV_LC, beside the next gap (vehicles 11 and 12): AV_LC's
    committed plan enters the lane ahead of vehicle 11, the second's gap leader, which follows it
    from its insertion on (it brakes; undisturbed it keeps its speed); the second's plan is made
    for that slower leader. Without the reaction, a first version's plan ran into vehicle 11 on SUMO."""
    scene_of = two_changers(scene, 6789.7)
    first = committed_plan(scene_of, 0)
    alone = planning_state(scene_of(SECOND), CONFIG, SETTINGS)
    state = planning_state(scene_of(SECOND), CONFIG, SETTINGS, (first,))
    assert state.leader_id == alone.leader_id == 11 and not state.committed[0].joins_gap
    track = state.committed[0]
    after = np.arange(state.steps + 1) >= track.k_insert
    assert alone.leader.v.min() == pytest.approx(alone.leader.v[0])  # undisturbed: its speed
    assert state.leader.v.min() < alone.leader.v[0] - 1.0  # behind AV_LC: it brakes
    assert np.all(track.x[after] - track.length - state.leader.x[after] > 0)  # and stays behind it
    with_it, without = plan(state, SETTINGS), plan(alone, SETTINGS)
    assert with_it.status == without.status == STATUS_OK
    assert with_it.selected.decisions[2] < without.selected.decisions[2]  # v_end: the slower leader's
