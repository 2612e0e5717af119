"""The road's lanes and the vehicles' roles, as lc_msgs/VehicleState numbers them.

Two lanes the RSU plans on (the target lane at y = lane_width, the origin lane at y = 0)
and an on-ramp beside the target lane (y = 2 lane_width; the `upstream_joiner` fault): a
vehicle there is on no lane the RSU plans on until it enters the target lane.
"""

from __future__ import annotations

import numpy as np

TARGET_LANE, ORIGIN_LANE, RAMP_LANE = 0, 1, 2
ROLE_HV, ROLE_AV, ROLE_AV_LC, ROLE_OBSTACLE = 0, 1, 2, 3  # as lc_msgs/VehicleState


OBSTACLE_ID_BASE = 1000  # the stopped vehicles' first id with fewer than 1000 target-lane vehicles


def first_obstacle_id(vehicles: int) -> int:
    """The stopped vehicles' first id: 1000, or the next power of ten above `vehicles` (the target
    lane's ids are 1..vehicles, AV_LC's 0): ids stay unique at any size."""
    return OBSTACLE_ID_BASE if vehicles < OBSTACLE_ID_BASE else 10 ** len(str(vehicles))


LANE_CHANGER_ID_OFFSET = 500  # further lane changers' ids: the stopped vehicles' first + this (<= 10 stopped)


def first_lane_changer_id(vehicles: int) -> int:
    """The first id of the lane changers behind AV_LC (`lane_change.more_lane_changers`)."""
    return first_obstacle_id(vehicles) + LANE_CHANGER_ID_OFFSET


def lane_y(lanes: np.ndarray, lane_width: float) -> np.ndarray:
    """Lateral position (m) of each lane's centre."""
    return np.select([lanes == TARGET_LANE, lanes == RAMP_LANE], [lane_width, 2.0 * lane_width], 0.0)


def settled_in_lane(y: float, heading: float, centre: float, lane_change: dict) -> bool:
    """Whether a tracked lane changer has reached the lane centred at `centre`: laterally within
    `lane_change.arrival_offset` of it and straight within `arrival_heading`. Only then does the
    simulator give it back to its car-following model, which keeps it on the centre: what is
    left to snap is no more than these (a plan's t_end alone left up to 1.2 m)."""
    return abs(y - centre) <= lane_change["arrival_offset"] and abs(heading) <= lane_change["arrival_heading"]
