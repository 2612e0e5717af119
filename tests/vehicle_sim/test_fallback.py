"""The car's own driving when its tracker goes silent (vehicle_sim.fallback): which lane, which way
it steers, within its bounds."""

import math

import numpy as np
import pytest
from vehicle_sim.fallback import FallbackSettings, fallback_lane, fallback_steering, target_lane_clear
from vehicle_sim.onboard_guard import GuardSettings

SETTINGS = FallbackSettings(2.0, 1.0, 0.5, 0.1, GuardSettings(True, 6.0, 6.0, 2.0, 9.0, 0.1))
LANE = 3.5


@pytest.mark.parametrize(("y", "centre"), [(0.0, 0.0), (1.74, 0.0), (1.75, 0.0), (1.76, LANE), (3.5, LANE)])
def test_it_goes_to_the_lane_its_centre_is_in_unless_the_target_lane_is_clear(y, centre):
    assert fallback_lane(y, LANE, clear=False) == centre
    assert fallback_lane(y, LANE, clear=True) == LANE


def traffic(x_front, y, v):
    """Vehicles (lc_ros.messages) at these front bumpers, lateral positions and speeds, 5 m long, 1.8 m wide."""
    from lc_ros.messages import Vehicles

    n = len(x_front)
    x_front, y, v = (np.asarray(q, float) for q in (x_front, y, v))
    length = np.full(n, 5.0)
    return Vehicles(0, np.arange(n), np.zeros(n, int), np.zeros(n, int), x_front - 2.5, y, np.zeros(n), v,
                    np.zeros(n), np.zeros(n), length, np.full(n, 1.8))  # fmt: skip


def gipps(gap, v, v_leader):
    """Gipps' safe speed by hand (b = b_l = 6, tau = 0.1, s0 = 2)."""
    b, tau = 6.0, 0.1
    return max(-b * tau + math.sqrt(b * b * tau * tau + b * (2 * (gap - 2.0) - v * tau + v_leader**2 / b)), 0.0)


@pytest.mark.parametrize("gap", [5.0, 15.0, 30.0])
def test_the_target_lane_is_clear_when_gipps_speed_toward_its_leader_allows_the_cars(gap):
    """The car (0, own lane) at 20 m/s; the target lane's leader (1) `gap` m ahead at 15 m/s."""
    scene = traffic([100.0, 100.0 + 5.0 + gap], [0.3, LANE], [20.0, 15.0])
    assert target_lane_clear(0, scene, LANE, SETTINGS.guard) == (gipps(gap, 20.0, 15.0) >= 20.0)


@pytest.mark.parametrize("gap", [5.0, 20.0, 60.0])
def test_the_target_lane_is_clear_when_its_follower_can_stay_behind_the_car(gap):
    """The car at 20 m/s; the target lane's follower (1) `gap` m behind at 25 m/s; a car in the
    car's own lane ahead (2) does not count."""
    scene = traffic([100.0, 100.0 - 5.0 - gap, 110.0], [0.3, LANE, 0.0], [20.0, 25.0, 0.0])
    assert target_lane_clear(0, scene, LANE, SETTINGS.guard) == (gipps(gap, 25.0, 20.0) >= 25.0)
    assert target_lane_clear(0, traffic([100.0], [0.3], [20.0]), LANE, SETTINGS.guard)  # an empty lane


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
