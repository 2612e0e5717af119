"""Merge sequencing (rsu_planner.merge_order) on hand-made states: which pending changer is planned
now and which is held for a later gap, in zipper and in FIFO order."""

from __future__ import annotations

import pytest
from rsu_planner.merge_order import CHANGER_GONE, CHANGER_NOT_IN_ORIGIN, HELD, PLAN, merge_slots

ORIGIN, TARGET = 0, 1
LENGTH, HEADWAY, JAM = 5.0, 1.6, 2.0  # a changer takes 5 + 2 + 1.6 s x the follower's speed


def slots(pending, rows, order="zipper", active=()):
    """rows: (id, lane, x_front, speed); every vehicle LENGTH long."""
    ids, lanes, x, v = zip(*rows, strict=True)
    return merge_slots(pending, active, ids, lanes, x, [LENGTH] * len(ids), v, ORIGIN, TARGET, order=order,
                       time_headway=HEADWAY, jam_distance=JAM)  # fmt: skip


# the open lane: A at 130 m and B at 80 m (net gap 45 m: one changer at 10 m/s, 5 + 2 + 16 = 23 m)
OPEN_LANE = [("A", TARGET, 130.0, 10.0), ("B", TARGET, 80.0, 10.0)]
TWO_BESIDE_ONE_GAP = [*OPEN_LANE, ("c1", ORIGIN, 110.0, 10.0), ("c2", ORIGIN, 100.0, 10.0)]


def test_two_avs_beside_one_gap_zipper_plans_the_front_one_and_holds_the_other_behind_its_follower():
    first, second = slots(["c2", "c1"], TWO_BESIDE_ONE_GAP)  # (asked in the queue's order: c2 first)
    assert (first.changer, first.status, first.slot, first.beside) == ("c2", HELD, 2, 1)
    assert (first.leader, first.follower) == ("B", None)  # behind B: open road
    assert (second.changer, second.status, second.slot, second.leader, second.follower) == ("c1", PLAN, 1, "A", "B")


def test_fifo_plans_both_into_the_one_gap():
    out = slots(["c2", "c1"], TWO_BESIDE_ONE_GAP, order="fifo")
    assert [(s.changer, s.status, s.slot) for s in out] == [("c2", PLAN, 1), ("c1", PLAN, 1)]


@pytest.mark.parametrize(
    ("a_x", "fits"),
    [
        (130.0, 1),  # net 45 m: one slot of 23 m
        (131.0, 2),  # net 46 m: exactly two
        (130.9, 1),  # just short of two
        (86.0, 1),  # net 1 m: no slot's length, but a gap always takes one
    ],
)
def test_a_gap_takes_as_many_changers_as_its_net_length_fits(a_x, fits):
    rows = [("A", TARGET, a_x, 10.0), ("B", TARGET, 80.0, 10.0)]
    rows += [(f"c{k}", ORIGIN, 84.0 - 0.5 * k, 10.0) for k in range(3)]  # all three beside A-B
    out = slots(["c0", "c1", "c2"], rows)
    assert [s.status for s in out] == [PLAN] * fits + [HELD] * (3 - fits)
    assert all(s.slot == 2 for s in out[fits:])


def test_a_queue_at_the_taper_alternates_one_changer_per_gap_front_to_back():
    """The open lane at 10 m spacing, stopped-ish (2 m/s: one changer per gap); four changers beside
    it at 4 m spacing: zipper gives each the first free gap at or behind its own."""
    open_lane = [(f"o{k}", TARGET, 200.0 - 10.0 * k, 2.0) for k in range(6)]
    changers = [(f"c{k}", ORIGIN, 198.0 - 4.0 * k, 2.0) for k in range(4)]  # 198, 194, 190, 186
    out = slots([f"c{k}" for k in range(4)], open_lane + changers)
    # beside: c0, c1 and c2 gap 1 (o0-o1; c2 level with o1, which counts behind), c3 gap 2
    assert [s.beside for s in out] == [1, 1, 1, 2]
    assert [s.slot for s in out] == [1, 2, 3, 4]
    assert [s.status for s in out] == [PLAN, HELD, HELD, HELD]
    assert [(s.leader, s.follower) for s in out] == [("o0", "o1"), ("o1", "o2"), ("o2", "o3"), ("o3", "o4")]


def test_a_changer_driving_a_plan_holds_its_gap():
    out = slots(["c2"], TWO_BESIDE_ONE_GAP, active=["c1"])
    assert (out[0].status, out[0].slot) == (HELD, 2)
    over = [("A", TARGET, 130.0, 10.0), ("B", TARGET, 80.0, 10.0), ("c1", TARGET, 110.0, 10.0),
            ("c2", ORIGIN, 100.0, 10.0)]  # fmt: skip
    # once over, c1 is one of the open lane's vehicles: c2's gap is now c1-B, free
    out = slots(["c2"], over, active=["c1"])
    assert (out[0].status, out[0].leader, out[0].follower) == (PLAN, "c1", "B")


def test_open_road_takes_any_number():
    rows = [("A", TARGET, 300.0, 25.0), *((f"c{k}", ORIGIN, 100.0 - 8.0 * k, 25.0) for k in range(3))]
    out = slots(["c0", "c1", "c2"], rows)
    assert [(s.status, s.slot, s.leader, s.follower) for s in out] == [(PLAN, 1, "A", None)] * 3


def test_a_changer_that_left_or_is_over_gets_a_status_not_a_slot():
    rows = [*OPEN_LANE, ("c1", TARGET, 110.0, 10.0)]
    gone, over = slots(["c9", "c1"], rows)
    assert (gone.status, gone.slot, gone.changer) == (CHANGER_GONE, -1, "c9")
    assert (over.status, over.slot) == (CHANGER_NOT_IN_ORIGIN, -1)
    assert slots([], rows) == []


def test_an_unknown_order_is_a_clear_error():
    with pytest.raises(ValueError, match="merge order 'lifo': allowed fifo, zipper"):
        slots(["c1"], TWO_BESIDE_ONE_GAP, order="lifo")


def test_ahead_of_the_whole_open_lane_is_open_road_too():
    rows = [("A", TARGET, 80.0, 10.0), ("c0", ORIGIN, 120.0, 10.0), ("c1", ORIGIN, 110.0, 10.0)]
    out = slots(["c0", "c1"], rows)
    assert [(s.status, s.slot, s.leader, s.follower) for s in out] == [(PLAN, 0, None, "A")] * 2


def test_the_spacing_a_gap_needs_is_at_the_followers_speed():
    """Net 45 m: at the follower's 5 m/s a changer takes 5 + 2 + 8 = 15 m, so three fit (at the
    leader's 30 m/s only one would)."""
    fast_leader = [("A", TARGET, 130.0, 30.0), ("B", TARGET, 80.0, 5.0)]
    rows = fast_leader + [(f"c{k}", ORIGIN, 110.0 - k, 5.0) for k in range(4)]
    assert [s.status for s in slots([f"c{k}" for k in range(4)], rows)] == [PLAN, PLAN, PLAN, HELD]


def test_a_changer_already_over_holds_no_gap_of_the_closing_lane():
    """c1, on a plan, is already in the open lane between A and B: it is one of the open lane's
    vehicles, not a changer beside a gap; c2 ahead of it goes into A-c1."""
    rows = [("A", TARGET, 130.0, 10.0), ("c1", TARGET, 85.0, 10.0), ("B", TARGET, 60.0, 10.0),
            ("c2", ORIGIN, 120.0, 10.0)]  # fmt: skip
    out = slots(["c2"], rows, active=["c1"])
    assert (out[0].status, out[0].leader, out[0].follower) == (PLAN, "A", "c1")


def test_level_changers_keep_the_request_queues_order():
    rows = [*OPEN_LANE, ("c1", ORIGIN, 100.0, 10.0), ("c2", ORIGIN, 100.0, 10.0)]
    assert [(s.changer, s.status) for s in slots(["c2", "c1"], rows)] == [("c2", PLAN), ("c1", HELD)]
    assert [(s.changer, s.status) for s in slots(["c1", "c2"], rows)] == [("c1", PLAN), ("c2", HELD)]
