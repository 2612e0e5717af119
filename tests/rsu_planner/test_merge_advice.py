"""Gap advice (rsu_planner.merge_advice) on hand-made states: who is asked to open the gap, and
why nobody is when nobody can be."""

from __future__ import annotations

import pytest
from rsu_planner.merge_advice import CHANGER_GONE, CHANGER_NOT_IN_ORIGIN, INVITE, NO_FOLLOWER, NOT_AV, gap_advice

ORIGIN, TARGET = 0, 1
KEYS = {"time_headway": 1.6, "space_headway": 2.0, "until": 312.0, "max_decel": 4.0}


def advice(changer, rows):
    """rows: (id, lane, x_front, is_av)."""
    ids, lanes, x, av = zip(*rows, strict=True)
    return gap_advice(changer, ids, lanes, x, av, ORIGIN, TARGET, **KEYS)


def test_two_avs_one_gap_the_one_behind_the_changers_front_is_asked():
    """AV 1 changes lanes beside the gap between AV 2 (ahead) and AV 3 (behind): AV 3 is asked,
    with the advice's headways, its end and its braking bound; AV 2, ahead, is not."""
    out = advice(1, [(1, ORIGIN, 100.0, True), (2, TARGET, 115.0, True), (3, TARGET, 96.0, True)])
    assert out.status == INVITE and out.vehicle == 3 and out.changer == 1
    assert (out.time_headway, out.space_headway, out.until, out.max_decel) == (1.6, 2.0, 312.0, 4.0)


def test_a_queue_at_the_taper_asks_only_the_nearest_follower_each_changer_its_own():
    """A queue in the target lane at 6 m spacing and two changers beside it: each asks the vehicle
    nearest behind its own front bumper (one exactly level counts as behind)."""
    queue = [(10 + k, TARGET, 200.0 - 6.0 * k, True) for k in range(8)]
    changers = [(1, ORIGIN, 188.0, True), (2, ORIGIN, 170.0, True)]
    first, second = advice(1, queue + changers), advice(2, queue + changers)
    assert (first.status, first.vehicle) == (INVITE, 12)  # x 188: level with the changer's front
    assert (second.status, second.vehicle) == (INVITE, 15)  # x 170
    assert first.vehicle != second.vehicle


@pytest.mark.parametrize(
    ("rows", "changer", "status"),
    [
        ([(1, ORIGIN, 100.0, True), (3, TARGET, 96.0, False)], 1, NOT_AV),  # a human: never controlled
        ([(1, ORIGIN, 100.0, True), (2, TARGET, 130.0, True)], 1, NO_FOLLOWER),  # nobody behind
        ([(1, TARGET, 100.0, True), (3, TARGET, 96.0, True)], 1, CHANGER_NOT_IN_ORIGIN),  # already over
        ([(3, TARGET, 96.0, True)], 1, CHANGER_GONE),  # the changer has left the road
        ([(1, ORIGIN, 100.0, True), (3, ORIGIN, 96.0, True)], 1, NO_FOLLOWER),  # an AV, but not in the target lane
    ],
)
def test_nobody_is_asked_who_cannot_be_and_the_status_says_why(rows, changer, status):
    out = advice(changer, rows)
    assert out.status == status
    assert out.vehicle is None or status == NOT_AV
