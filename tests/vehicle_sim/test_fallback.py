"""The car's own driving when its tracker goes silent (vehicle_sim.fallback): which lane, which way
it steers, within its bounds."""

import math

import pytest
from vehicle_sim.fallback import FallbackSettings, fallback_lane, fallback_steering
from vehicle_sim.onboard_guard import GuardSettings

SETTINGS = FallbackSettings(2.0, 1.0, 0.5, 0.1, GuardSettings(True, 6.0, 6.0, 2.0, 9.0, 0.1))
LANE = 3.5


@pytest.mark.parametrize(("y", "centre"), [(0.0, 0.0), (1.74, 0.0), (1.75, 0.0), (1.76, LANE), (3.5, LANE)])
def test_it_goes_to_the_lane_its_centre_is_in(y, centre):
    assert fallback_lane(y, LANE) == centre


def test_it_steers_toward_the_centre_and_straightens_there_within_its_bound():
    assert fallback_steering(1.0, 0.0, 20.0, 0.0, 2.8, SETTINGS) < 0  # right, back to its lane
    assert fallback_steering(2.5, 0.0, 20.0, LANE, 2.8, SETTINGS) > 0  # left, on into the target lane
    assert fallback_steering(LANE, 0.0, 20.0, LANE, 2.8, SETTINGS) == 0.0  # on the centre, straight
    assert fallback_steering(LANE, 0.05, 20.0, LANE, 2.8, SETTINGS) < 0  # heading out: turned back
    for y in (-10.0, 10.0):
        for speed in (0.0, 0.5, 30.0):
            assert abs(fallback_steering(y, 0.0, speed, 0.0, 2.8, SETTINGS)) <= SETTINGS.max_steer


def test_its_lateral_speed_is_capped():
    """Far from the centre the heading it steers for gives at most max_lateral_speed sideways."""
    speed, far = 20.0, 50.0
    wanted = math.asin(SETTINGS.max_lateral_speed / speed)
    yaw_rate = wanted / SETTINGS.heading_time
    expected = min(math.atan(yaw_rate * 2.8 / speed), SETTINGS.max_steer)
    assert fallback_steering(0.0, 0.0, speed, far, 2.8, SETTINGS) == pytest.approx(expected)
