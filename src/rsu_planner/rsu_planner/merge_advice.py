"""Gap advice: the AV behind a planned gap is asked to open it for the changer ("inviter").

Who is asked: the vehicle in the target lane nearest behind the changer's front bumper, the
one that becomes its follower when it moves over. Only an AV in the target lane can be asked
(humans stay uncontrolled); anything else is a status saying why, never an error. The advice
is a gap to keep to the changer as if it were already ahead — a time headway no shorter than
the AV's own, a standstill gap — held until the plan's end, its braking bounded by the
planner's follower_decel_max (the deceleration the plan already allows its followers,
planner.yaml). ROS-free: the work zone applies it (SUMO's openGap), a node would send it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

INVITE, NO_FOLLOWER, NOT_AV, CHANGER_GONE, CHANGER_NOT_IN_ORIGIN = (
    "invite", "no follower", "follower not an AV", "changer gone", "changer not in its origin lane"
)  # fmt: skip


@dataclass(frozen=True)
class GapAdvice:
    """What the follower is asked (status INVITE), or why nobody is (vehicle None)."""

    status: str
    changer: object  # ids: as the state names its vehicles
    vehicle: object = None  # the AV asked to open the gap
    time_headway: float = 0.0  # s, to the changer as its leader
    space_headway: float = 0.0  # m, net gap at standstill
    until: float = 0.0  # s, simulation time the advice holds to
    max_decel: float = 0.0  # m/s^2, the hardest braking it may apply for it


def gap_advice(changer, ids, lanes, x_front, is_av, origin_lane: int, target_lane: int, *, time_headway: float,
               space_headway: float, until: float, max_decel: float) -> GapAdvice:  # fmt: skip
    """The advice for the follower of `changer`'s gap in `target_lane`, from one traffic state:
    `ids`, `lanes`, `x_front` (m), `is_av` per vehicle."""
    ids, lanes, x_front, is_av = (np.asarray(a) for a in (ids, lanes, x_front, is_av))
    where = np.flatnonzero(ids == changer)
    if not where.size:
        return GapAdvice(CHANGER_GONE, changer)
    me = int(where[0])
    if lanes[me] != origin_lane:
        return GapAdvice(CHANGER_NOT_IN_ORIGIN, changer)
    behind = np.flatnonzero((lanes == target_lane) & (x_front <= x_front[me]) & (ids != changer))
    if not behind.size:
        return GapAdvice(NO_FOLLOWER, changer)
    follower = int(behind[np.argmax(x_front[behind])])
    if not is_av[follower]:
        return GapAdvice(NOT_AV, changer, ids[follower].item())
    return GapAdvice(INVITE, changer, ids[follower].item(), time_headway, space_headway, until, max_decel)
