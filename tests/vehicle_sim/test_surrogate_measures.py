"""Collisions and the surrogate safety measures (SUMO's SSM definitions, lanes by occupancy) on hand-built scenes.

Every expectation is computed by hand: a stopped leader, bodies that already overlap, a car
half across the line, a cut-in from the side, a car alongside in the other lane, a pile-up.
Lanes: the target lane at y = 3.5 m, the origin lane at y = 0; cars 5 m long and 2 m wide.
"""

import numpy as np
import pytest
from paretolane.recording.runlog import RunLog
from vehicle_sim.metrics.safety import collision_pairs, surrogate_measures
from vehicle_sim.road import ORIGIN_LANE, ROLE_AV_LC, ROLE_HV, ROLE_OBSTACLE, TARGET_LANE

DT, T0 = 0.1, 300.0


def scene(x, v, y, roles, lanes=None, ids=None) -> RunLog:
    """A log of k steps of n vehicles from (k, n) positions and speeds (rows: steps)."""
    x, v, y = (np.atleast_2d(np.asarray(a, float)) for a in (x, v, y))
    k, n = x.shape
    t = T0 + DT * np.arange(k)
    lanes = np.where(np.abs(y - 3.5) < 1.75, TARGET_LANE, ORIGIN_LANE) if lanes is None else np.asarray(lanes)
    return RunLog(
        t=t, wall=t, ids=np.arange(n) if ids is None else np.asarray(ids), roles=np.asarray(roles),
        lanes=lanes, x_front=x, y_front=y, heading=np.zeros((k, n)), v=v, a=np.zeros((k, n)),
        jerk=np.zeros((k, n)), length=np.full(n, 5.0), width=np.full(n, 2.0),
    )  # fmt: skip


def test_a_stopped_leader_gives_the_follower_its_ttc_and_drac():
    """20 m/s toward a standing car whose rear is 40 m ahead: TTC 2 s, DRAC 20^2 / 80 = 5 m/s^2."""
    log = scene([[0.0, 45.0]], [[20.0, 0.0]], [[3.5, 3.5]], [ROLE_HV, ROLE_OBSTACLE], ids=[7, 1000])
    m = surrogate_measures(log, T0)
    assert m["min_ttc_s"] == pytest.approx(2.0)
    assert m["min_ttc_pair"] == [7, 1000]
    assert m["max_drac_m_s2"] == pytest.approx(5.0)
    assert m["min_net_gap_m"] == pytest.approx(40.0)
    assert collision_pairs(log) == []


def test_bodies_that_overlap_have_no_ttc_and_touch_once():
    """Follower's front 2 m into the leader's rear (net gap -2 m) at every step, closing at 5 m/s:
    no TTC or DRAC (they are not about to touch: they touch), one collision, at its first step."""
    x = [[14.0, 17.0], [14.5, 17.0], [15.0, 17.0]]  # net gaps -2, -2.5, -3 m
    log = scene(x, [[5.0, 0.0]] * 3, [[0.0, 0.0]] * 3, [ROLE_HV, ROLE_HV], ids=[3, 4])
    m = surrogate_measures(log, T0)
    assert m["min_ttc_s"] is None and m["max_drac_m_s2"] == 0.0
    assert m["min_net_gap_m"] == pytest.approx(-3.0)
    assert collision_pairs(log) == [(T0, 3, 4)]
    assert surrogate_measures(log, T0, pairs=[])["min_ttc_s"] is None  # a TTC needs a gap, contact known or not


def test_a_car_half_across_the_line_collides_with_the_car_it_overlaps_in_the_other_lane():
    """AV_LC's centre at y = 2 m (its lane still the origin lane) reaches 1 m into the target
    lane's car beside it (|3.5 - 2| = 1.5 < 2), whose front is 2 m ahead of AV_LC's rear: a
    collision, although their recorded lanes differ (the conservative lane convention)."""
    log = scene([[52.0, 50.0]] * 2, [[15.0, 20.0]] * 2, [[2.0, 3.5]] * 2, [ROLE_AV_LC, ROLE_HV],
                lanes=[[ORIGIN_LANE, TARGET_LANE]] * 2, ids=[0, 5])  # fmt: skip
    assert collision_pairs(log) == [(T0, 5, 0)]
    side_by_side = scene([[52.0, 50.0]], [[15.0, 20.0]], [[0.0, 3.5]], [ROLE_AV_LC, ROLE_HV], ids=[0, 5])
    assert collision_pairs(side_by_side) == []  # in its own lane: beside, not touching


def test_a_car_alongside_in_the_other_lane_is_nobodys_leader():
    """A faster car's lane has a slow car 20 m ahead in the other lane only: no TTC, no pair."""
    log = scene([[0.0, 25.0]], [[30.0, 10.0]], [[0.0, 3.5]], [ROLE_HV, ROLE_HV])
    m = surrogate_measures(log, T0)
    assert m["min_ttc_s"] is None and m["min_net_gap_m"] is None
    assert collision_pairs(log) == []


def test_a_cut_in_counts_from_the_step_its_body_reaches_the_lane():
    """AV_LC moves 1 m/step toward the target lane 15 m (net) ahead of a follower closing at
    10 m/s: no pair at y = 0 (its body reaches 1 m, the line is at 1.75 m), a pair from y = 1
    (its body reaches 2 m, over the line: the lane-occupancy convention) with TTC 14 / 10 = 1.4 s
    at that step; the gap then closes 1 m per step."""
    y = [[0.0, 3.5], [1.0, 3.5], [2.0, 3.5], [3.0, 3.5]]
    x = [[20.0 + 2.0 * k, 0.0 + 3.0 * k] for k in range(4)]  # AV_LC 20 m/s, follower 30 m/s
    v = [[20.0, 30.0]] * 4
    log = scene(x, v, y, [ROLE_AV_LC, ROLE_HV], ids=[0, 5])
    m = surrogate_measures(log, T0)
    # steps 2 and 3: net gaps 24 - 5 - 6 = 13 and 26 - 5 - 9 = 12 m, closing 10 m/s
    assert m["min_ttc_s"] == pytest.approx(1.2)
    assert m["min_ttc_t"] == pytest.approx(T0 + 3 * DT)
    assert m["min_ttc_pair"] == [5, 0]
    before = surrogate_measures(scene(x[:1], v[:1], y[:1], [ROLE_AV_LC, ROLE_HV], ids=[0, 5]), T0)
    assert before["min_ttc_s"] is None  # not yet in the lane
    crossing = surrogate_measures(scene(x[:2], v[:2], y[:2], [ROLE_AV_LC, ROLE_HV], ids=[0, 5]), T0)
    assert crossing["min_ttc_s"] == pytest.approx(1.4) and crossing["min_ttc_t"] == pytest.approx(T0 + DT)


@pytest.mark.parametrize("y_av_lc, in_old_lane", [(0.0, True), (1.5, True), (2.5, True), (2.8, False), (3.5, False)])
def test_a_car_straddling_the_line_counts_against_both_lanes(y_av_lc, in_old_lane):
    """AV_LC (2 m wide) at 20 m/s, a standing car 30 m (net) ahead in its old lane and a follower
    10 m (net) behind it in the target lane at 25 m/s: the standing car is its leader while its
    body still reaches into the old lane (y - 1 < 1.75: TTC 30 / 20 = 1.5 s), and the follower
    follows it from the moment its body reaches the target lane (y + 1 > 1.75: TTC 10 / 5 = 2 s);
    bodies beside each other never touch here (the car's centre is 1.5-3.5 m from theirs)."""
    x = [[40.0, 75.0, 25.0]]  # AV_LC, the standing car (rear at 70 m), the follower (front at 25 m)
    log = scene(x, [[20.0, 0.0, 25.0]], [[y_av_lc, 0.0, 3.5]], [ROLE_AV_LC, ROLE_OBSTACLE, ROLE_HV],
                lanes=[[ORIGIN_LANE, ORIGIN_LANE, TARGET_LANE]], ids=[0, 1000, 5])  # fmt: skip
    m = surrogate_measures(log, T0, lane_width=3.5)
    in_target = y_av_lc + 1.0 > 1.75
    expected = [ttc for ttc, counts in ((1.5, in_old_lane), (2.0, in_target)) if counts]
    assert m["min_ttc_s"] == pytest.approx(min(expected))
    assert m["min_ttc_pair"] == ([0, 1000] if in_old_lane else [5, 0])
    assert m["max_drac_m_s2"] == pytest.approx(max((20.0**2 / 60.0) if in_old_lane else 0.0,
                                                   (5.0**2 / 20.0) if in_target else 0.0))  # fmt: skip


def test_a_pile_up_counts_each_pair_that_touches_once_and_two_standing_cars_never():
    """Two standing cars nose to tail (bodies 15-20 m and 20-25 m: touching, a queue of wrecks,
    never counted) and a car driving into the rear one (net gaps 3, 1, -1 m) and on into the
    front one (25 - 5 - 21 = -1 m): two collisions, each at its first step, the first pair not
    counted again when the car is past it."""
    x = [[20.0, 25.0, front] for front in (12.0, 14.0, 16.0, 21.0)]
    log = scene(x, [[0.0, 0.0, 20.0]] * 4, [[0.0, 0.0, 0.0]] * 4, [ROLE_OBSTACLE, ROLE_OBSTACLE, ROLE_HV],
                ids=[1000, 1001, 9])  # fmt: skip
    assert collision_pairs(log) == [(T0 + 2 * DT, 9, 1000), (pytest.approx(T0 + 3 * DT), 9, 1001)]
