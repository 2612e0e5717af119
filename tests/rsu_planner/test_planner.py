"""rsu_planner core: costs, weights, constraints, ellipses, reference agreement, NSGA-II plan, selection."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from lc_ros.config_io import ConfigError
from rsu_planner.compiled_costs import step_cost
from rsu_planner.ellipse import ellipse_distance, ellipse_distance_dense, semi_axes
from rsu_planner.evaluation import CONSTRAINT_NAMES, cost_weights, evaluate, safety_cost, weighted_terms
from rsu_planner.planner import STATUS_INFEASIBLE, STATUS_OK, non_dominated, plan, select
from rsu_planner.scalar_reference import evaluate_scalar
from rsu_planner.settings import load_planner_settings, prediction_overrides
from rsu_planner.state import follower_weights, planning_state
from rsu_planner.trajectory import lane_change_motion, natural_distance
from vehicle_sim.engines import LINE_TOLERANCE
from vehicle_sim.parameters import AV, HV, load_drivers
from vehicle_sim.scenario import build_scene, load_scenario

SETTINGS = load_planner_settings()


@pytest.fixture(scope="module")
def paper_state():
    config = load_scenario()
    return planning_state(build_scene(config), config, SETTINGS)


def violated(state, decision, settings=SETTINGS) -> set[str]:
    g = evaluate(state, np.array([decision], float), settings).constraints[0]
    return {name for name, value in zip(CONSTRAINT_NAMES, g, strict=True) if value > 0}


def test_cost_terms_hand_computed():
    costs = SETTINGS["costs"]
    # approaching at 5 m/s with a 20 m net gap: 25 + 1 / (400 + 0.1)
    assert float(safety_cost(25.0, 20.0, 20.0, costs)) == pytest.approx(25.0 + 1 / 400.1)
    # pulling away: lambda = 0
    assert float(safety_cost(20.0, 25.0, 20.0, costs)) == pytest.approx(1 / 400.1)
    paper = {**costs, "safety_sign": "paper"}
    assert float(safety_cost(20.0, 25.0, 20.0, paper)) == pytest.approx(25.0 + 1 / 400.1)
    terms = weighted_terms(np.array(4.0), np.array(5.0), np.array(1.0), costs)
    assert terms == pytest.approx([4 / 8 / 3, 5 / 25 / 3, 1 / 0.5 / 3])
    # the planner's per-step sum is the realised costs' stack summed, to the last bit
    rng = np.random.default_rng(3)
    comfort, efficiency, safety = rng.uniform(0, 10, (3, 40, 7)) ** rng.uniform(-3, 3, (3, 40, 7))
    weights = cost_weights(costs)
    summed = np.vectorize(lambda *terms: step_cost(*terms, weights))(comfort, efficiency, safety)
    assert np.array_equal(summed, weighted_terms(comfort, efficiency, safety, costs).sum(axis=-1))


def test_follower_weights_eq_21_22():
    w = follower_weights(np.array([25.0, 25.0]), np.array([80.0, 20.0]), 20.0, 100.0)
    sigma = np.array([5 / np.sqrt(20.0), 5 / np.sqrt(80.0)])
    assert w == pytest.approx(sigma / sigma.sum())
    assert follower_weights(np.array([20.0, 20.0, 20.0]), np.array([0.0, -50, -90]), 20.0, 10.0) == pytest.approx(
        [1 / 3] * 3
    )  # all dv = 0: eq. 22 undefined, equal weights


def test_motion_continuous_with_stage1_and_natural_distance(paper_state):
    motion = lane_change_motion(paper_state, np.array([[0.6, 6.0, 26.0, 0.0]]))
    k0, k1 = motion.k_start[0], motion.k_end[0]
    s1 = paper_state.stage1
    assert motion.x[0, k0] == pytest.approx(s1.x[k0]) and motion.vx[0, k0] == pytest.approx(s1.v[k0])
    assert motion.ax[0, k0] == pytest.approx(s1.a[k0])
    assert motion.vx[0, k1] == pytest.approx(26.0) and motion.ax[0, k1] == pytest.approx(0.0, abs=1e-9)
    assert motion.y[0, k1] == pytest.approx(3.5) and motion.vy[0, k1] == pytest.approx(0.0, abs=1e-9)
    assert motion.x_coeffs[0, 5] == pytest.approx(0.0, abs=1e-12)  # offset 0: the t^5 term vanishes
    assert motion.distance[0] == pytest.approx(natural_distance(s1.v[k0], s1.a[k0], 26.0, 6.0))
    assert np.max(motion.vy[0]) == pytest.approx(1.875 * 3.5 / 6.0, rel=1e-3)


def test_compiled_motion_equals_the_quintics_numpy_table_bit_for_bit(paper_state):
    """The motion kernel reads tau's powers from two small tables (every i dt, every row's T);
    its quintic segment equals numpy's table of the same polynomials on the clipped tau
    (`quintic.derivative_table`) to the last bit, also from mid-manoeuvre (a replan's start)."""
    from rsu_planner.quintic import derivative_table

    rng = np.random.default_rng(3)
    decisions = np.round(rng.uniform([0, 0.3, 15, -15], [3, 8, 30, 15], (200, 4)), 1)
    for state in (paper_state, replace(paper_state, lateral=np.array([1.2, 0.6, -0.3]))):
        motion = lane_change_motion(state, decisions)
        k = np.arange(state.steps + 1)
        duration = decisions[:, 1]
        tau = np.clip((k[None, :] - motion.k_start[:, None]) * state.dt, 0.0, duration[:, None])
        table = derivative_table(np.stack([motion.x_coeffs, motion.y_coeffs], axis=1), tau)
        quintic = (k[None, :] >= motion.k_start[:, None]) & (k[None, :] <= motion.k_end[:, None])
        got = (motion.x, motion.vx, motion.ax, motion.jx, motion.y, motion.vy, motion.ay, motion.jy)
        for (axis, derivative), values in zip(np.ndindex(2, 4), got, strict=True):
            assert np.array_equal(values[quintic], table[:, axis, derivative][quintic])


def test_constraint_cases_name_the_right_constraint(paper_state):
    # through the stopped vehicles: a slow lane change speeding up in AV_LC's own lane
    assert "collision_obstacle" in violated(paper_state, [0.0, 6.0, 23.0, 14.0])
    # over the jerk limit: 15 m/s in 3 s with a short distance
    assert "jerk" in violated(paper_state, [0.0, 3.0, 15.0, -9.0])
    # cuts in too close to vehicle 11: late, slow and short (vehicle 11 brakes at its 9 m/s^2 bound)
    assert {"collision_follower", "follower_collision", "follower_decel"} <= violated(
        paper_state, [1.5, 3.0, 15.0, -15.0]
    )
    # into vehicle 10: fast and short
    assert "collision_leader" in violated(paper_state, [0.0, 4.0, 29.0, -4.0])
    assert violated(paper_state, [0.0, 6.0, 26.0, 0.0]) == set()


def test_follower_decel_constraint_binds_on_idm_followers_and_is_off_at_inf():
    """Paper mode's IDM follower brakes at its 9 m/s^2 bound on the cut-in: the realistic
    constraint (4 m/s^2) rejects that plan, follower_decel_max = inf (the paper) accepts it;
    the ACC follower of the realistic mode is predicted to brake by 2.79 m/s^2 only. The
    planner predicts with its own `prediction` model: one that assumes ACC does not see it."""
    config = load_scenario()
    idm_scene = build_scene(config, load_drivers(overrides=["av.model=idm"]))
    knows_idm = load_planner_settings(overrides=["prediction.av.model=idm"])
    idm_state = planning_state(idm_scene, config, knows_idm)
    paper = load_planner_settings(overrides=["prediction.av.model=idm", "constraints.follower_decel_max=inf"])
    decision = np.array([[0.0, 6.0, 26.0, 0.0]])
    assert violated(idm_state, decision[0], knows_idm) == {"follower_decel"}
    assert violated(idm_state, decision[0], paper) == set()
    assumes_acc = planning_state(idm_scene, config, SETTINGS)  # the world's IDM, the RSU's ACC
    assert violated(assumes_acc, decision[0]) == set()
    idm_eval = evaluate(idm_state, decision, knows_idm)
    assert idm_eval.followers.a.min() == pytest.approx(-9.0)  # clipped at emergency_decel
    g = idm_eval.constraints[0, CONSTRAINT_NAMES.index("follower_decel")]
    assert g == pytest.approx(9.0 - 4.0)
    # braking a follower would apply without the lane change is not the plan's: its limit rises to it
    assert np.all(idm_state.follower_decel_undisturbed < 0.01)  # the platoon at equilibrium
    first = int(np.argmax((-idm_eval.followers.a[0]).max(axis=0)))  # the follower braking hardest
    braking_anyway = idm_state.follower_decel_undisturbed.copy()
    braking_anyway[first] = 7.5
    anyway = replace(idm_state, follower_decel_undisturbed=braking_anyway)
    others = np.delete((-idm_eval.followers.a[0]).max(axis=0), first).max()
    expected = max(9.0 - 7.5, others - 4.0)
    assert evaluate(anyway, decision, knows_idm).constraints[0, CONSTRAINT_NAMES.index("follower_decel")] == (
        pytest.approx(expected)
    )
    assert evaluate_scalar(anyway, decision[0], knows_idm)[2][CONSTRAINT_NAMES.index("follower_decel")] == (
        pytest.approx(expected)
    )
    acc_eval = evaluate(planning_state(build_scene(config), config, SETTINGS), decision, SETTINGS)
    # IDM + CAH at the cut-in (v 25, v_l 20, net gap 15 m, leader's a 0): -2.7895 m/s^2
    assert acc_eval.followers.a.min() == pytest.approx(-2.7895, abs=2e-3)


def test_ellipse_contains_the_vehicle_corners_and_distance_matches_dense_reference():
    a, b = semi_axes(5.0, 2.0, SETTINGS["constraints"]["ellipse_scale"])
    assert (2.5 / a) ** 2 + (1.0 / b) ** 2 == pytest.approx(1.0)  # corners on the ellipse
    assert (2.5 / 2.5) ** 2 + (1.0 / 1.0) ** 2 > 1.0  # the paper's C_a, C_b leave them outside
    rng = np.random.default_rng(7)
    errors = []
    x1, y1 = 30.0, 3.5  # off the origin: an ellipse there is not its own mirror image
    for _ in range(60):
        x2, y2 = x1 + rng.uniform(-9, 9), y1 + rng.uniform(-4, 4)
        h1, h2 = rng.uniform(-0.2, 0.2, 2)
        estimate = float(ellipse_distance(x1, y1, h1, a, b, x2, y2, h2, a, b, points=32, far=10.0))
        exact = ellipse_distance_dense(x1, y1, h1, a, b, x2, y2, h2, a, b, samples=2000)
        assert (estimate < 0) == (exact < 0)
        if exact >= 0:
            errors.append(estimate - exact)
    errors = np.array(errors)
    assert errors.size > 10
    assert np.all(errors >= -1e-3) and np.all(errors <= SETTINGS["constraints"]["safety_margin"])


def test_dense_reference_hand_computed():
    """The reference itself, on shapes whose distance is known in closed form."""
    # circles r = 1 with centres 5 m apart: 5 - 2; overlapping 1.5 m apart: the deepest point 0.5 m in
    assert ellipse_distance_dense(30, 3, 0, 1, 1, 35, 3, 0, 1, 1) == pytest.approx(3.0, abs=1e-3)
    assert ellipse_distance_dense(30, 3, 0, 1, 1, 31.5, 3, 0, 1, 1) == pytest.approx(-0.5, abs=1e-3)
    # a small circle inside a large one (no point of the large one inside the small): R - r deep
    assert ellipse_distance_dense(30, 3, 0, 3, 3, 30, 3, 0, 0.5, 0.5) == pytest.approx(-2.5, abs=1e-3)
    assert ellipse_distance_dense(30, 3, 0, 0.5, 0.5, 30, 3, 0, 3, 3) == pytest.approx(-2.5, abs=1e-3)
    # 4 samples are the 4 vertices: in line along x, a1 + a2 apart; along y, b1 + b2
    assert ellipse_distance_dense(0, 0, 0, 3, 1, 10, 0, 0, 2, 1, samples=4) == pytest.approx(10 - 3 - 2)
    assert ellipse_distance_dense(0, 0, 0, 3, 1, 0, 10, 0, 2, 0.5, samples=4) == pytest.approx(10 - 1 - 0.5)
    # a thin ellipse turned +45 deg reaches (2.12, 2.12) and holds a small circle at (2, 2);
    # turned -45 deg it passes the circle at 2 sqrt(2) minus both half-widths
    assert ellipse_distance_dense(0, 0, math.pi / 4, 3, 0.1, 2, 2, 0, 0.1, 0.1) < 0
    far = ellipse_distance_dense(0, 0, -math.pi / 4, 3, 0.1, 2, 2, 0, 0.1, 0.1)
    assert far == pytest.approx(2 * math.sqrt(2) - 0.2, abs=1e-3)
    # a rigid motion of the pair changes nothing: a circle inside an ellipse on its major axis,
    # the pair turned 45 deg about the ellipse's centre
    inside = ellipse_distance_dense(0, 0, 0, 3, 1, 1.5 * math.sqrt(2), 0, 0, 0.2, 0.2)
    assert inside < -0.5
    assert ellipse_distance_dense(0, 0, math.pi / 4, 3, 1, 1.5, 1.5, 0, 0.2, 0.2) == pytest.approx(inside, abs=2e-3)
    # on the turned ellipse's major axis, 4 m out: 4 - a - r
    on_axis = 4 / math.sqrt(2)
    beyond_tip = ellipse_distance_dense(0, 0, math.pi / 4, 3, 1, on_axis, on_axis, 0, 0.5, 0.5)
    assert beyond_tip == pytest.approx(0.5, abs=1e-3)


def test_ellipse_distance_same_on_any_number_of_threads():
    from vehicle_sim.numba_threads import threads

    rng = np.random.default_rng(5)
    x1, y1, x2 = rng.uniform(-6, 6, (3, 9, 31))
    h1 = rng.uniform(-0.3, 0.3, (9, 31))
    d = ellipse_distance(x1, y1, h1, 3.5, 1.4, x2, 3.5, 0.0, 3.5, 1.4, points=24, far=0.3)
    with threads(1):
        alone = ellipse_distance(x1, y1, h1, 3.5, 1.4, x2, 3.5, 0.0, 3.5, 1.4, points=24, far=0.3)
    assert np.array_equal(d, alone) and (d < 0.3).sum() > 20  # many pairs estimated, not bounded


def test_closest_approach_equals_the_minimum_over_every_pair():
    """Branch and bound leaves estimates out, never the minimum: equal bit for bit, also where
    the ellipses overlap, turn, or meet only at a few samples, and on any number of threads."""
    from rsu_planner.ellipse import closest_approach
    from vehicle_sim.numba_threads import threads

    rng = np.random.default_rng(11)
    for spread in (0.5, 3.0, 8.0):  # mostly overlapping .. mostly apart
        x1, y1 = rng.uniform(-spread, spread, (2, 40, 151))
        x2 = rng.uniform(-spread, spread, (40, 151))
        h1, h2 = rng.uniform(-0.4, 0.4, (2, 40, 151))
        args = (x1, y1, h1, 3.5, 1.4, x2, 0.7, h2, 3.0, 1.2)
        every = ellipse_distance(*args, points=24, far=0.3).min(axis=-1)
        assert np.array_equal(closest_approach(*args, points=24, far=0.3), every)
        with threads(1):
            assert np.array_equal(closest_approach(*args, points=24, far=0.3), every)
    # broadcast operands, as the planner passes a leader's (1, K) path against (N, K) candidates
    x = np.linspace(0.0, 30.0, 151)[None, :] + rng.uniform(-2, 2, (20, 1))
    y = np.linspace(0.0, 3.5, 151)[None, :] * rng.uniform(0.2, 1.0, (20, 1))
    args = (x, y, 0.1, 3.5, 1.4, np.linspace(8.0, 36.0, 151)[None, :], 3.5, 0.0, 3.5, 1.4)
    every = ellipse_distance(*args, points=24, far=0.3).min(axis=-1)
    assert np.array_equal(closest_approach(*args, points=24, far=0.3), every) and (every < 0.3).any()


def test_closest_approach_to_tracks_side_by_side_is_the_least_of_each():
    """Several tracks side by side (ellipse 2's T K samples against ellipse 1's K, as the planner
    passes the obstacles or the commitments) give the least of each track's closest approach, bit
    for bit: smooth paths that meet in a few blocks, far ones, overlapping ones, a track of
    another size; a width that is no whole number of tracks is refused."""
    from rsu_planner.ellipse import closest_approach

    rng = np.random.default_rng(12)
    t = np.linspace(0.0, 15.0, 151)[None, :]
    x1 = rng.uniform(15, 25, (30, 1)) * t
    y1 = 3.5 * np.clip(t / 5 - 0.5, 0, 1) * rng.uniform(0.3, 1.0, (30, 1))
    h1 = np.arctan2(np.gradient(y1, axis=1), np.gradient(x1, axis=1))
    flat = 0 * t
    tracks = [
        (22.0 * t + 80.0, 3.5 + flat, flat, 3.5, 1.4),  # a leader in the target lane
        (330.0 + flat, flat, flat, 3.0, 1.2),  # a stopped vehicle in the own lane
        (22.0 * t - 90.0, 3.5 + flat, 0.05 + flat, 5.0, 1.6),  # a longer vehicle from behind, turned
        (2000.0 + flat, 7.0 + flat, flat, 3.5, 1.4),  # far away throughout
    ]
    each = [closest_approach(x1, y1, h1, 3.5, 1.4, *track, points=24, far=0.3) for track in tracks]
    side = [np.concatenate([np.broadcast_to(q[i], t.shape) for q in tracks], axis=1) for i in range(5)]
    together = closest_approach(x1, y1, h1, 3.5, 1.4, *side, points=24, far=0.3)
    assert np.array_equal(together, np.min(each, axis=0))
    assert (np.min(each, axis=0) < 0).any() and (np.min(each, axis=0) > 0.3).any()  # overlaps and rows apart
    every = ellipse_distance(x1, y1, h1, 3.5, 1.4, *tracks[0], points=24, far=0.3).min(axis=-1)
    assert np.array_equal(each[0], every)
    with pytest.raises(ValueError, match="side by side"):
        closest_approach(x1, y1, h1, 3.5, 1.4, side[0][:, :200], side[1][:, :200], 0.0, 3.5, 1.4)


def test_pairwise_sum_is_numpys_sum():
    """The compiled costs sum as numpy sums a row (`compiled_costs.pairwise_sum`), to the last bit."""
    from rsu_planner.compiled_costs import pairwise_sum

    rng = np.random.default_rng(2)
    for n in [*range(0, 140), 255, 256, 257, 700, 2049]:
        values = rng.random(n) * 10.0 ** rng.uniform(-4, 4, n)
        assert pairwise_sum(values, 0, n) == values.sum(), n
    values = rng.random(600)
    assert pairwise_sum(values, 37, 400) == values[37:437].sum()


def test_evaluation_same_on_any_number_of_threads(paper_state):
    from vehicle_sim.numba_threads import threads

    decisions = np.round(np.random.default_rng(8).uniform((0, 3, 15, -15), (3, 8, 30, 15), (50, 4)), 1)
    every = evaluate(paper_state, decisions, SETTINGS)
    with threads(1):
        alone = evaluate(paper_state, decisions, SETTINGS)
    assert np.array_equal(every.objectives, alone.objectives) and np.array_equal(every.constraints, alone.constraints)
    assert np.array_equal(every.motion.x, alone.motion.x) and np.array_equal(every.motion.jy, alone.motion.jy)


def test_cheap_bound_is_a_lower_bound_and_replaces_only_pairs_beyond_far():
    from rsu_planner.ellipse import lower_bound

    a, b = semi_axes(5.0, 2.0, SETTINGS["constraints"]["ellipse_scale"])
    rng = np.random.default_rng(3)
    x2, y2 = rng.uniform(-12, 12, 400), rng.uniform(-5, 5, 400)
    h1, h2 = rng.uniform(-0.3, 0.3, 400), rng.uniform(-0.3, 0.3, 400)
    # ellipse 1 off the origin (distances do not depend on where the pair stands)
    x1, y1 = 30.0, 3.5
    estimate = ellipse_distance(x1, y1, h1, a, b, x2 + x1, y2 + y1, h2, a, b, points=24, far=np.inf)
    bound = lower_bound(x1, y1, h1, a, b, x2 + x1, y2 + y1, h2, a, b)
    assert np.allclose(estimate, ellipse_distance(0, 0, h1, a, b, x2, y2, h2, a, b, points=24, far=np.inf))
    # the circles' gap by hand: centres 10 m apart on one line, radii the larger semi-axes
    assert lower_bound(0.0, 3.0, 0.0, 2.0, 1.0, 10.0, 3.0, 0.0, 2.5, 1.0) == pytest.approx(10.0 - 2.0 - 2.5)
    apart = estimate >= 0  # bound <= exact <= estimate + 1e-3 (the estimate's own test above)
    assert np.all(bound[apart] <= estimate[apart] + 1e-3)
    assert np.all(bound[~apart] < 0)  # an overlap is never hidden
    side_by_side = (np.abs(x2) < 2) & (np.abs(y2) > 3.4)  # adjacent lanes: circles overlap, boxes do not
    assert side_by_side.any() and np.all(bound[side_by_side] > 0)
    with_far = ellipse_distance(x1, y1, h1, a, b, x2 + x1, y2 + y1, h2, a, b, points=24, far=0.3)
    near = estimate < 0.3
    assert near.any() and (~near).any()
    assert np.array_equal(with_far[near], estimate[near])  # every pair that could matter is estimated
    assert np.all(with_far[~near] >= np.minimum(bound[~near], 0.3) - 1e-12)


def test_box_bound_of_turned_ellipses_matches_dense_sampling():
    """The boxes' gap of two turned ellipses, their half-extents taken from 200 001 boundary points."""
    from rsu_planner.ellipse import lower_bound

    theta = np.linspace(0.0, 2 * np.pi, 200_001)

    def half_extents(a, b, h):  # of the box around the ellipse turned by h
        x = a * np.cos(theta) * np.cos(h) - b * np.sin(theta) * np.sin(h)
        y = a * np.cos(theta) * np.sin(h) + b * np.sin(theta) * np.cos(h)
        return x.max(), y.max()

    (a1, b1, h1), (a2, b2, h2) = (2.6, 1.1, 0.3), (2.4, 1.0, -0.2)
    (ex1, ey1), (ex2, ey2) = half_extents(a1, b1, h1), half_extents(a2, b2, h2)

    def bound(dx, dy):
        return lower_bound(1.0, 2.0, h1, a1, b1, 1.0 + dx, 2.0 + dy, h2, a2, b2)

    # side by side (adjacent lanes), one behind the other, diagonal: the boxes beat the circles
    assert bound(0.5, 4.2) == pytest.approx(4.2 - ey1 - ey2, abs=1e-6)
    assert bound(9.0, 0.0) == pytest.approx(9.0 - ex1 - ex2, abs=1e-6)
    assert bound(5.0, 4.2) == pytest.approx(np.hypot(5.0 - ex1 - ex2, 4.2 - ey1 - ey2), abs=1e-6)
    # boxes 0.5 m apart along x, overlapping in y: 0.5 m, above the circles' 0.365 m
    dx = 0.5 + ex1 + ex2
    assert dx - a1 - a2 < 0.5 and bound(dx, 0.0) == pytest.approx(0.5, abs=1e-6)


def test_vectorised_evaluation_equals_scalar_reference(paper_state):
    _assert_equals_scalar_reference(paper_state, SETTINGS)


@pytest.mark.parametrize(
    ("scenario", "planner"),
    [
        (["lane_change.insertion_rule=lateral_overlap"], ["cost_horizon=plan_end", "costs.safety_sign=paper"]),
        (["lane_change.insertion_rule=t0"], ["costs.safety_form=ttc"]),
        (["backend=sumo"], []),  # the followers see AV_LC at lateral overlap, its own cost switches at t_start
    ],
)
def test_vectorised_evaluation_equals_scalar_reference_across_options(scenario, planner):
    """The other insertion rules, cost window and safety-term conventions, on a state with
    followers of two sizes that are accelerating at t0 (not at equilibrium)."""
    config = load_scenario(overrides=scenario)
    drivers = load_drivers(overrides=["hv.length=4.4", "hv.width=1.7"])
    settings = load_planner_settings(overrides=planner + prediction_overrides(drivers))
    state = planning_state(build_scene(config, drivers), config, settings)
    params = state.follower_params  # column 0: the virtual leader; 1, 2: the first followers (AV, HV)
    assert params.length[1] != params.length[2] and params.width[1] != params.width[2]
    followers = replace(state.followers, a=np.linspace(-0.6, 0.4, state.followers.a.size))
    # about the default scenario's plan (wait 0, 3.6 s, 25.1 m/s, 3.1 m): few followers collide
    _assert_equals_scalar_reference(replace(state, followers=followers), settings, (0, 3, 23, 0), (1, 5, 28, 6))


@pytest.mark.parametrize("lane_width", [3.0, 3.5])
def test_on_sumo_the_rsu_predicts_sumo_s_models_and_its_moment_of_seeing_a_changer(lane_width):
    """SUMO drives its AVs on IDM (no cut-in heuristic) and its followers see a changer once its
    centre is over the line: the RSU predicts that (vehicle_sim.engines), while AV_LC's own cost
    keeps the scenario's rule; the builtin world stays as configured."""
    drivers = load_drivers()
    settings = load_planner_settings(overrides=prediction_overrides(drivers))
    assert settings["prediction"]["av"]["model"] == "acc"
    width = [f"lane_change.lane_width={lane_width}"]
    for backend, seen, acc in (
        ("builtin", ("t_start", 1.5), True),
        ("sumo", ("lateral_overlap", lane_width / 2 - LINE_TOLERANCE), False),
    ):
        config = load_scenario(overrides=[f"backend={backend}", *width])
        state = planning_state(build_scene(config, drivers), config, settings)
        assert (state.insertion_rule, state.insertion_offset) == seen
        assert (state.own_leader_rule, state.own_leader_offset) == ("t_start", 1.5)
        avs = state.follower_params.model == AV
        assert avs.any() and bool(np.all(state.follower_params.coolness[avs] > 0)) is acc
        assert config["lane_change"]["insertion_rule"] == "t_start"  # the scenario itself is not changed


def test_vectorised_evaluation_equals_scalar_reference_with_one_follower():
    """m = 1: the compiled costs sum its steps as numpy sums a row (pairwise), not in turn."""
    config = load_scenario()
    drivers = load_drivers()
    settings = load_planner_settings(overrides=["followers=1", *prediction_overrides(drivers)])
    state = planning_state(build_scene(config, drivers), config, settings)
    assert state.followers.x.shape == (2,)  # the virtual leader and one follower
    _assert_equals_scalar_reference(state, settings)


def test_each_follower_is_held_to_its_own_braking_limit_and_weighed_by_its_own_weight(paper_state):
    """Followers with different braking limits (their undisturbed braking above
    follower_decel_max, each its own) and different weights: the kernels index each follower's
    own, as the scalar reference does (every follower of the default state shares one limit,
    which hid a kernel reading follower 0's for all)."""
    m = paper_state.follower_weights.size
    limit = SETTINGS["constraints"]["follower_decel_max"]
    state = replace(
        paper_state,
        # the first follower (the one that brakes hardest) never binds: the next ones do, each at its own
        follower_decel_undisturbed=limit + np.r_[5.0, np.linspace(0.0, 1.0, m - 1)],
        follower_weights=np.linspace(2.0, 0.5, m) / np.linspace(2.0, 0.5, m).sum(),
    )
    _assert_equals_scalar_reference(state, SETTINGS)
    rng = np.random.default_rng(11)
    decisions = np.round(rng.uniform((0, 3, 15, -15), (3, 8, 30, 15), (10, 4)), 1)
    column = CONSTRAINT_NAMES.index("follower_decel")
    shared = evaluate(paper_state, decisions, SETTINGS).constraints[:, column]
    own = evaluate(state, decisions, SETTINGS).constraints[:, column]
    assert not np.allclose(own, shared)  # the limits matter here: the test can tell them apart


def _assert_equals_scalar_reference(state, settings, low=(0, 3, 15, -15), high=(3, 8, 30, 15), atol=1e-9):
    rng = np.random.default_rng(11)
    decisions = np.round(rng.uniform(low, high, (10, 4)), 1)
    batch = evaluate(state, decisions, settings)
    checked = 0
    for i, decision in enumerate(decisions):
        j_lc, j_tf, g = evaluate_scalar(state, decision, settings)
        g = np.array(g)
        collides = CONSTRAINT_NAMES.index("follower_collision")
        if batch.constraints[i, collides] > 0:  # a follower collides: past it the dynamics amplify rounding
            assert g[collides] > 0
            continue
        checked += 1
        assert j_lc == pytest.approx(batch.objectives[i, 0], abs=1e-9, rel=1e-12)
        assert j_tf == pytest.approx(batch.objectives[i, 1], abs=1e-9, rel=1e-12)
        assert np.allclose(g, batch.constraints[i], rtol=0, atol=atol)
    assert checked >= 4


def test_same_seed_same_front_and_selection(paper_state):
    quick = load_planner_settings(overrides=["solver.population=20", "solver.generations=8"])
    first, second = plan(paper_state, quick), plan(paper_state, quick)
    assert first.status == STATUS_OK
    assert np.array_equal(first.front_objectives, second.front_objectives)
    assert np.array_equal(first.front_decisions, second.front_decisions)
    front = first.front_objectives
    assert len(non_dominated(front)) == len(front)  # mutually non-dominated
    norms = np.hypot(front[:, 0], front[:, 1])
    assert np.hypot(first.selected.j_lc, first.selected.j_tf) == pytest.approx(norms.min())
    assert first.baseline.j_lc == pytest.approx(front[:, 0].min())
    assert np.allclose(np.round(first.front_decisions * 10), first.front_decisions * 10, atol=1e-9)  # 0.1 grid


def test_selection_rules_on_hand_made_front():
    front = np.array([[1.0, 10.0], [3.0, 4.0], [6.0, 2.0], [12.0, 1.0]])
    assert select(front, "min_norm") == 1  # |(3, 4)| = 5 is the smallest
    assert select(front, "leftmost") == 0
    assert select(front, "weighted_sum", 0.0) == 0  # weight 0 reproduces the baseline
    assert select(front, "weighted_sum", 2.0) == 2  # 6 + 4 = 10 < 3 + 8 = 11


def test_infeasible_names_binding_constraint():
    config = load_scenario(overrides=["lane_change.obstacle_distance=8"])  # the wreck right in front
    state = planning_state(build_scene(config), config, SETTINGS)
    quick = load_planner_settings(overrides=["solver.population=20", "solver.generations=3"])
    result = plan(state, quick)
    assert result.status == STATUS_INFEASIBLE and result.selected is None
    assert "stopped vehicles" in result.reason


def test_settings_validation():
    with pytest.raises(ConfigError, match=r"decisions.wait: expected \[low, high\]"):
        load_planner_settings(overrides=["decisions.wait=[3, 1]"])
    with pytest.raises(ConfigError, match="t_start >= t0"):
        load_planner_settings(overrides=["decisions.wait=[-1, 2]"])
    with pytest.raises(ConfigError, match=r"selection\.rule"):
        load_planner_settings(overrides=["selection.rule=best"])


def test_plan_cli_json_plot_exhaustive(tmp_path):
    import json
    import subprocess
    import sys

    out_json, out_png = tmp_path / "plan.json", tmp_path / "front.png"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "paretolane.cli",
            "plan",
            "--set",
            "solver.population=20",
            "--set",
            "solver.generations=6",
            "--json",
            str(out_json),
            "--plot",
            str(out_png),
            "--exhaustive",
            "1.5",
        ],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    data = json.loads(out_json.read_text())
    assert data["status"] == "OK" and data["selected"]["total"] <= data["baseline"]["total"] + 1e-12
    front = np.array(data["front"]["objectives"])
    assert data["tangent_circle_radius"] == pytest.approx(np.hypot(front[:, 0], front[:, 1]).min())  # nearest point
    assert data["selected"]["j_lc"] >= front[:, 0].min() == pytest.approx(data["baseline"]["j_lc"])
    # 20 x 6 against the step-1.5 grid: 0.554 (2026-12-15); a solver that only samples gets far less
    assert data["exhaustive"]["hypervolume_ratio"] >= 0.5
    assert "hypervolume NSGA-II / exhaustive" in result.stdout and "tangent circle radius" in result.stdout
    assert out_png.read_bytes()[:4] == b"\x89PNG"


def test_plan_cli_bad_input_exit_2():
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "plan", "--set", "costs.n_comfort=-1"], capture_output=True, text=True
    )
    assert result.returncode == 2 and "costs.n_comfort: -1.0 out of range" in result.stderr
    result = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "plan", "--set", "av.time_headway=99"], capture_output=True, text=True
    )
    assert result.returncode == 2 and "av.time_headway: 99.0 out of range" in result.stderr


def test_safety_form_ttc_hand_computed():
    costs = {**SETTINGS["costs"], "safety_form": "ttc"}
    assert float(safety_cost(25.0, 20.0, 20.0, costs)) == pytest.approx(5.0 / 20.0)  # approaching 5 m/s at 20 m
    assert float(safety_cost(20.0, 25.0, 20.0, costs)) == 0.0  # pulling away
    from rsu_planner.scalar_reference import _safety

    assert _safety(25.0, 20.0, 20.0, costs) == pytest.approx(0.25)


def test_split_evaluation_equals_one_process_bit_for_bit(paper_state):
    """Shares of a batch evaluated by worker processes give exactly the whole batch's rows,
    and a plan with workers is the plan without; a worker that dies is replaced by this process."""
    from rsu_planner.parallel import SplitEvaluator

    rng = np.random.default_rng(3)
    decisions = np.round(rng.uniform([0, 3, 15, -15], [3, 8, 30, 15], (61, 4)), 1)  # an odd size: unequal shares
    whole = evaluate(paper_state, decisions, SETTINGS)
    quick = load_planner_settings(overrides=["solver.population=20", "solver.generations=6"])
    alone = plan(paper_state, quick)
    with SplitEvaluator(3) as evaluator:
        evaluator.bind(paper_state, SETTINGS)
        objectives, constraints = evaluator(decisions)
        assert np.array_equal(objectives, whole.objectives) and np.array_equal(constraints, whole.constraints)
        shared = plan(paper_state, quick, evaluator=evaluator)
        assert np.array_equal(shared.front_objectives, alone.front_objectives)
        assert np.array_equal(shared.front_decisions, alone.front_decisions)
        evaluator._workers[0].kill()  # a crashed worker: its share is evaluated here from then on
        evaluator._workers[0].join()
        objectives, constraints = evaluator(decisions)
        assert np.array_equal(objectives, whole.objectives) and np.array_equal(constraints, whole.constraints)
        assert evaluator.processes == 2
    with pytest.raises(ValueError, match="out of range"):
        SplitEvaluator(0)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("hv.emergency_decel=3", "hv.emergency_decel: 3 m/s^2 is below hv.hard_braking_decel 4.5 m/s^2"),
        ("av.coolness=1.5", "av.coolness: 1.5 out of range; allowed [0, 1]"),
        ("av.model=gipps", "av.model: 'gipps' not allowed; allowed one of 'idm', 'acc'"),
        ("constraints.follower_decel_max=-1", "constraints.follower_decel_max: -1.0 out of range"),
    ],
)
def test_bounds_and_models_bad_input_exit_2(override, message):
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "plan", "--set", override], capture_output=True, text=True
    )
    assert result.returncode == 2 and message in result.stderr, result.stderr


def test_modes_give_the_realistic_and_paper_plans(tmp_path):
    """`plan --mode paper`: IDM followers, no follower constraint, so the selected plan makes
    vehicle 11 brake at its 9 m/s^2 bound; the default realistic mode keeps every follower's
    predicted deceleration within follower_decel_max (4 m/s^2)."""
    import json
    import subprocess
    import sys

    def run(mode: str) -> dict:
        out = tmp_path / f"{mode}.json"
        result = subprocess.run(
            [sys.executable, "-m", "paretolane.cli", "plan", "--mode", mode, "--json", str(out)],
            capture_output=True,
            text=True,
        )
        assert result.returncode == 0, result.stderr
        return json.loads(out.read_text())

    realistic, paper = run("realistic"), run("paper")
    assert realistic["status"] == paper["status"] == "OK"
    for choice in ("selected", "baseline"):
        assert realistic[choice]["predicted_min_follower_accel_m_s2"] >= -4.0
        assert paper[choice]["predicted_min_follower_accel_m_s2"] == pytest.approx(-9.0)


def test_human_follower_is_predicted_as_the_simulator_drives_it_through_a_cut_in_at_t0():
    """A human follower (vehicle 11 with first_class HV) answers a cut-in at t0 only after its
    reaction time: the planner's prediction equals the simulator's run of the same quintic.
    (Before, its history was filled with the answer to AV_LC, as if AV_LC had been there for
    tau already: 2.8 m/s too slow after 1 s in a drawn scenario.)"""
    from types import SimpleNamespace

    from paretolane.experiments.common import offline_run

    config = load_scenario(overrides=["target_lane.first_class=HV"])
    scene = build_scene(config)
    state = planning_state(scene, config, SETTINGS)
    decision = np.array([0.0, 6.0, 24.0, 0.0])
    predicted = evaluate(state, decision[None, :], SETTINGS).followers
    log = offline_run(SimpleNamespace(scenario=config), SimpleNamespace(decisions=decision), state, scene)
    columns = [log.column(int(i)) for i in state.follower_ids]
    assert scene.params.model[columns[0]] == HV
    assert np.max(np.abs(predicted.v[0] - log.v[:, columns])) < 0.01  # m/s over the 15 s horizon
    assert np.max(np.abs(predicted.x[0] - log.x_front[:, columns])) < 0.05  # m


ONE_SIGNATURE_RUN = """
import json, numba
from rsu_planner import compiled_costs, ellipse
from rsu_planner.evaluation import evaluate, evaluate_motion
from rsu_planner.planner import plan
from rsu_planner.receding import abort_motion, follow_motion
from rsu_planner.settings import load_planner_settings, prediction_overrides
from rsu_planner.state import planning_state
from vehicle_sim import kernels
from vehicle_sim.parameters import load_drivers
from vehicle_sim.scenario import build_scene, load_scenario
drivers = load_drivers()
settings = load_planner_settings(overrides=prediction_overrides(drivers) + ["solver.generations=3"])
config = load_scenario()
state = planning_state(build_scene(config, drivers), config, settings)
kernels.warm_up()
result = plan(state, settings)
evaluate(state, result.selected.decisions[None, :], settings)
for motion in (abort_motion(state, 3.0), follow_motion(state, 3.0)):
    evaluate_motion(state, motion, settings)
print(json.dumps({f"{m.__name__}.{name}": len(f.signatures) for m in (kernels, compiled_costs, ellipse)
                  for name, f in vars(m).items() if isinstance(f, numba.core.registry.CPUDispatcher) and f.signatures}))
"""


def test_each_kernel_is_compiled_for_one_signature_on_every_evaluation_path():
    """A plan, a one-row batch, an abort's and a follow path's evaluation (the receding RSU's)
    and the warm-up call each compiled kernel with the same array types: a second signature
    would be compiled in the middle of a run (seconds, a lockstep replan's timeout at risk)."""
    import json
    import subprocess
    import sys

    result = subprocess.run([sys.executable, "-c", ONE_SIGNATURE_RUN], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    counts = json.loads(result.stdout.strip().splitlines()[-1])
    assert {"vehicle_sim.kernels.run_prescribed_leader", "rsu_planner.compiled_costs.costs_and_bounds"} <= set(counts)
    assert all(count == 1 for count in counts.values()), counts
