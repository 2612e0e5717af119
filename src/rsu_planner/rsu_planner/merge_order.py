"""Merge sequencing: which of the pending lane changers the RSU plans now, in zipper order.

Every batch (a few tenths of a second of pending requests) the changers in the closing lane are
given slots, the gaps of the open lane between consecutive vehicles (gap k: behind the open
lane's k-th vehicle from the front, ahead of the (k+1)-th; the gap ahead of everyone and the one
behind everyone are open road). A changer is beside the gap whose follower is the nearest
open-lane vehicle at or behind its front bumper (as `merge_advice` names the follower). `zipper`:
changers already driving a plan hold the gaps beside them; the pending ones, front to back, each
take the first gap at or behind their own that still has room — as many changers as its net
length fits at one equilibrium spacing each (changer length + standstill gap + time headway x the
follower's speed), at least one — so the closing lane's vehicles go one per gap, alternating with
the open lane's, the zipper the field prescribes at a lane drop. A changer whose slot is its own
gap is planned now (the planner plans into the gap beside it); one whose slot is further back is
held and asks again next batch, when traffic has moved. `fifo`: every pending changer is planned
now, in the request queue's order (two may go into one gap; the commitments keep them apart).
ROS-free; the work zone calls it, a node would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ORDERS = ("fifo", "zipper")
PLAN, HELD, CHANGER_GONE, CHANGER_NOT_IN_ORIGIN = "plan", "held", "changer gone", "changer not in its origin lane"


@dataclass(frozen=True)
class Slot:
    """A pending changer's slot (status PLAN or HELD), or why it has none (slot -1)."""

    status: str
    changer: object  # ids: as the state names its vehicles
    slot: int = -1  # gap index in the open lane, 0 = ahead of its front vehicle
    beside: int = -1  # the gap beside the changer now
    leader: object = None  # the open-lane vehicle ahead of the slot (None: open road)
    follower: object = None  # the open-lane vehicle behind the slot (None: open road)


def merge_slots(pending, active, ids, lanes, x_front, lengths, v, origin_lane: int, target_lane: int, *,
                order: str, time_headway: float, jam_distance: float) -> list[Slot]:  # fmt: skip
    """The slots of the `pending` changers (in the order given: the request queue's), from one traffic
    state: `ids`, `lanes`, `x_front` (m), `lengths` (m), `v` (m/s) per vehicle; `active`: changers
    whose plans hold the gaps beside them. `time_headway` (s) and `jam_distance` (m): the spacing a
    changer takes in a gap."""
    if order not in ORDERS:
        raise ValueError(f"merge order {order!r}: allowed {', '.join(ORDERS)}")
    ids, lanes = np.asarray(ids), np.asarray(lanes)
    x_front, lengths, v = (np.asarray(q, float) for q in (x_front, lengths, v))
    row = {vid: k for k, vid in enumerate(ids.tolist())}
    lane_order = np.flatnonzero(lanes == target_lane)
    lane_order = lane_order[np.argsort(-x_front[lane_order], kind="stable")]  # the open lane, front to back
    ahead_of = -x_front[lane_order]  # ascending, for searchsorted

    def beside(k: int) -> int:  # the open-lane vehicles strictly ahead of its front: the gap's index
        return int(np.searchsorted(ahead_of, -x_front[k], side="left"))

    def vehicle(j: int):
        return ids[lane_order[j]].item() if 0 <= j < lane_order.size else None

    def room(gap: int, changer: int) -> float:  # changers the gap holds; open road holds any number
        if gap == 0 or gap == lane_order.size:
            return math.inf
        leader, follower = lane_order[gap - 1], lane_order[gap]
        net = x_front[leader] - lengths[leader] - x_front[follower]
        spacing = lengths[changer] + jam_distance + time_headway * v[follower]
        return max(1.0, math.floor(net / spacing))

    taken: dict[int, int] = {}
    for vid in active:
        k = row.get(vid)
        if k is not None and lanes[k] == origin_lane:
            gap = beside(k)
            taken[gap] = taken.get(gap, 0) + 1
    found = [(vid, row.get(vid)) for vid in pending]
    placed = {}
    queue = [(vid, k) for vid, k in found if k is not None and lanes[k] == origin_lane]
    if order == "zipper":
        queue.sort(key=lambda item: -x_front[item[1]])  # front to back: the one nearest the taper first
    for vid, k in queue:
        own = beside(k)
        gap = own
        if order == "zipper":
            while taken.get(gap, 0) >= room(gap, k):
                gap += 1
            taken[gap] = taken.get(gap, 0) + 1
        placed[vid] = Slot(PLAN if gap == own else HELD, vid, gap, own, vehicle(gap - 1), vehicle(gap))
    out = []
    for vid, k in found:
        if k is None:
            out.append(Slot(CHANGER_GONE, vid))
        elif vid not in placed:
            out.append(Slot(CHANGER_NOT_IN_ORIGIN, vid))
        else:
            out.append(placed[vid])
    return out
