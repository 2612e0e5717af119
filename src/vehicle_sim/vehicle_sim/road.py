"""The road's lanes and the vehicles' roles, as lc_msgs/VehicleState numbers them.

Two lanes the RSU plans on (the target lane at y = lane_width, the origin lane at y = 0)
and an on-ramp beside the target lane (y = 2 lane_width; the `upstream_joiner` fault): a
vehicle there is on no lane the RSU plans on until it enters the target lane.
"""

from __future__ import annotations

import numpy as np

TARGET_LANE, ORIGIN_LANE, RAMP_LANE = 0, 1, 2
ROLE_HV, ROLE_AV, ROLE_AV_LC, ROLE_OBSTACLE = 0, 1, 2, 3  # as lc_msgs/VehicleState


def lane_y(lanes: np.ndarray, lane_width: float) -> np.ndarray:
    """Lateral position (m) of each lane's centre."""
    return np.select([lanes == TARGET_LANE, lanes == RAMP_LANE], [lane_width, 2.0 * lane_width], 0.0)
