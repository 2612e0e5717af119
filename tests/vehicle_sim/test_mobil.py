"""MOBIL (Kesting, Treiber & Helbing 2007) on hand-made states: safety, incentive, politeness."""

from __future__ import annotations

import numpy as np
import pytest
from vehicle_sim.mobil import MobilSettings, mobil_verdict, model_acceleration, neighbours
from vehicle_sim.parameters import AV, EXTERNAL, HV, load_drivers
from vehicle_sim.road import ORIGIN_LANE, ROLE_AV, ROLE_HV, ROLE_OBSTACLE, TARGET_LANE
from vehicle_sim.scenario import observed_params

EGO = 0


def _world(follower_x: float, follower_v: float, obstacle_x: float = 100.0, follower_role: int = ROLE_HV):
    """The ego (an AV, x = 0, 20 m/s) in the origin lane behind a standing obstacle; in the target
    lane a leader 40 m ahead at 25 m/s and a follower at (follower_x, follower_v)."""
    roles = [ROLE_AV, follower_role, ROLE_HV, ROLE_OBSTACLE]
    models = [AV, HV if follower_role == ROLE_HV else AV, HV, EXTERNAL]
    params = observed_params(roles, models, [5.0] * 4, [1.8] * 4, load_drivers())
    x = np.array([0.0, follower_x, 40.0, obstacle_x])
    v = np.array([20.0, follower_v, 25.0, 0.0])
    lanes = np.array([ORIGIN_LANE, TARGET_LANE, TARGET_LANE, ORIGIN_LANE])
    return x, v, np.zeros(4), lanes, params


def _verdict(world, politeness=0.0, safe_decel=4.0, threshold=0.1):
    x, v, a, lanes, params = world
    return mobil_verdict(EGO, x, v, a, lanes, TARGET_LANE, params, MobilSettings(politeness, safe_decel, threshold))


def test_neighbours_by_front_bumper():
    x = np.array([0.0, -20.0, 40.0, 100.0])
    lanes = np.array([ORIGIN_LANE, TARGET_LANE, TARGET_LANE, ORIGIN_LANE])
    assert neighbours(x, lanes, TARGET_LANE, 0) == (2, 1)
    assert neighbours(x, lanes, ORIGIN_LANE, 0) == (3, -1)


def test_changes_toward_a_free_lane_away_from_a_standing_car():
    """A follower far behind: safe, and the obstacle ahead makes staying worse than going."""
    verdict = _verdict(_world(-80.0, 20.0, obstacle_x=40.0))
    assert verdict.change and verdict.reason == "change"
    assert (verdict.new_leader, verdict.new_follower) == (2, 1)
    assert verdict.new_follower_accel > -4.0 and verdict.incentive > 0


@pytest.mark.parametrize("safe_decel", [1.0, 2.0, 4.0, 5.6, 5.7, 6.0, 9.0])
def test_unsafe_exactly_when_the_new_follower_would_brake_beyond_b_safe(safe_decel):
    """A follower 25 m behind at 22 m/s would brake at about 5.66 m/s² behind the ego: over a sweep
    of b_safe the change is unsafe exactly while ã_n < -b_safe (the incentive is large throughout)."""
    world = _world(-25.0, 22.0, obstacle_x=40.0)
    x, v, a, _, params = world
    a_n = model_acceleration(params, 1, v[1], v[0], a[0], x[0] - x[1], params.length[0])
    assert -5.7 < a_n < -5.6
    verdict = _verdict(world, safe_decel=safe_decel)
    assert verdict.new_follower_accel == pytest.approx(a_n) and verdict.incentive > 1.0
    assert verdict.change == (a_n >= -safe_decel)
    assert verdict.reason == ("change" if a_n >= -safe_decel else "unsafe")


def test_an_overlap_is_unsafe_whatever_the_accelerations():
    verdict = _verdict(_world(-2.0, 20.0), safe_decel=9.0)  # the follower's front 2 m behind the ego's
    assert not verdict.change and verdict.reason == "unsafe"


def test_politeness_weighs_the_followers_loss():
    """Far from the obstacle the ego gains a little; the follower loses more: p = 0 goes, p = 1 stays."""
    world = _world(-30.0, 25.0, obstacle_x=400.0)
    selfish, polite = _verdict(world, politeness=0.0, safe_decel=9.0), _verdict(world, politeness=1.0, safe_decel=9.0)
    assert selfish.change
    assert not polite.change and polite.reason == "no incentive"
    assert polite.incentive < selfish.incentive


def test_threshold_holds_back_a_marginal_change():
    world = _world(-80.0, 20.0, obstacle_x=40.0)
    gain = _verdict(world, threshold=0.0).incentive
    assert _verdict(world, threshold=gain - 0.01).change
    assert not _verdict(world, threshold=gain + 0.01).change
