"""What happens to a tracked lane change before each step under the receding-horizon RSU: one
rule for every loop that drives it (the offline loop, paretolane.offline.closed_loop, and the
simulator's Lockstep, the node graph's).

Before a step, in this order: a replan's decision that acts now (`apply_decision`), then the
lane change's end (`settle_lane_change`): AV_LC's arrival in the target lane, or the end of an
abort's return to its own lane. The loops keep their own records of the plan (a reference for
the tracker, a LaneChangePlan); the simulator's schedule changes here only.
"""

from __future__ import annotations

from collections.abc import Callable

ARRIVED = "arrived"  # in the target lane: car following there from now on
RETURNED = "returned"  # back in its own lane after an abort: IDM there from now on


def apply_decision(sim, t: float, t_start: float | None) -> bool:
    """A decision acting at `t` on the simulator's schedule: a plan (its `t_start`) moves the
    execution point, a cancel (`t_start` None) ends the lane change. Both only while AV_LC is
    still in its lane (stage 1): past the execution point the lane change is driven on (the
    reference changes, the schedule does not). Whether the schedule changed."""
    if sim.in_stage2(t):
        return False
    if t_start is None:
        sim.cancel_lane_change()
    else:
        sim.schedule_lane_change(t_start)
    return True


def settle_lane_change(
    sim, t: float, end_reached: bool, aborting: bool, settled: Callable[[float], bool], lane_width: float
) -> str | None:
    """The lane change's end before the step at `t`, once its active plan's t_end is reached
    (`end_reached`): ARRIVED when AV_LC is in stage 2 and its plant has settled in the target
    lane (`settled(lane_width)`: vehicle_sim.road.settled_in_lane about that lane's centre);
    RETURNED when the plan was an abort and the plant has settled back in its own lane
    (`settled(0.0)`). None while the car still moves: it is tracked on, never put on a centre."""
    if not end_reached:
        return None
    if not aborting:
        if sim.in_stage2(t) and settled(lane_width):
            sim.finish_lane_change(lane_width)
            return ARRIVED
        return None
    if settled(0.0):
        sim.end_lane_change()
        return RETURNED
    return None
