"""LCM and IDM (paper eq. 1-8) against hand-computed numbers, references and derivatives."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from vehicle_sim.car_following import IdmParams, LcmParams
from vehicle_sim.kernels import NET_GAP_FLOOR

from vehicle_sim import car_following as cf
from vehicle_sim import kernels

# LCM defaults of drivers.yaml: A, v_desire, b, B, tau
LCM_VALUES = dict(
    max_accel=5.0,
    desired_speed=33.0,
    decel=4.0,
    leader_decel=4.0,
    reaction_time=1.0,
    jam_distance=3.0,
)
# IDM defaults: A, v0, b, T, s_jam, s1, delta
IDM_VALUES = dict(
    max_accel=0.73,
    desired_speed=31.0,
    comfort_decel=1.67,
    time_headway=1.6,
    jam_distance=2.0,
    s1=0.0,
    delta=4.0,
)

LCM = LcmParams(**LCM_VALUES)
IDM = IdmParams(**IDM_VALUES)


def test_lcm_hand_computed():
    # v = 25, v_l = 20, s = 60, l = 5, s_jam = 3: s* = 625/8 - 400/8 + 25 + 5 + 3 = 61.125 m
    assert float(cf.lcm_desired_spacing(25.0, 20.0, 5.0, LCM)) == pytest.approx(61.125)
    # a = 5 (1 - 25/33 - e^(1 - 60/61.125)) = 5 (0.242424 - 1.018575) = -3.88076
    assert float(cf.lcm_acceleration(25.0, 20.0, 60.0, 5.0, LCM)) == pytest.approx(-3.88076, abs=1e-5)
    # v = 20, v_l = 25: s* = 50 - 78.125 + 20 + 5 + 3 = -0.125 < 0, the spacing term vanishes
    assert float(cf.lcm_acceleration(20.0, 25.0, 60.0, 5.0, LCM)) == pytest.approx(5 * (1 - 20 / 33.0))


def test_idm_hand_computed():
    # v = 20, v_l = 25, gap 55: dynamic = 32 + 20 (-5) / (2 sqrt(0.73 * 1.67)) = -13.29 < 0 -> s* = s_jam = 2
    got = float(cf.idm_acceleration(20.0, 25.0, 60.0, 5.0, IDM))
    assert got == pytest.approx(0.73 * (1 - (20 / 31) ** 4 - (2 / 55) ** 2), rel=1e-12)
    # approaching: v = 25, v_l = 20: s* = 2 + 40 + 25 * 5 / (2 sqrt(1.2191)) = 42 + 56.606
    s_star = 2 + 40 + 125 / (2 * math.sqrt(0.73 * 1.67))
    got = float(cf.idm_acceleration(25.0, 20.0, 60.0, 5.0, IDM))
    assert got == pytest.approx(0.73 * (1 - (25 / 31) ** 4 - (s_star / 55) ** 2), rel=1e-12)


def test_free_road_limits():
    assert float(cf.lcm_acceleration(10.0, 10.0, np.inf, 5.0, LCM)) == pytest.approx(5 * (1 - 10 / 33.0))
    assert float(cf.idm_acceleration(10.0, 10.0, np.inf, 5.0, IDM)) == pytest.approx(0.73 * (1 - (10 / 31) ** 4))


def test_equilibria_hold_zero_acceleration():
    for v in (5.0, 15.0, 25.0):
        gap = cf.idm_equilibrium_gap(v, IDM)
        assert abs(float(cf.idm_acceleration(v, v, gap + 5.0, 5.0, IDM))) < 1e-12
        spacing = cf.lcm_equilibrium_spacing(v, 5.0, LCM)
        assert abs(float(cf.lcm_acceleration(v, v, spacing, 5.0, LCM))) < 1e-12
    # the paper's steady state at 25 m/s (headway = spacing / speed)
    assert (cf.idm_equilibrium_gap(25.0, IDM) + 5) / 25 == pytest.approx(2.41, abs=0.005)
    assert cf.lcm_equilibrium_spacing(25.0, 5.0, LCM) / 25 == pytest.approx(3.19, abs=0.01)
    # the benchmark values with eq. 2 as printed (the 3.35 s)
    assert cf.lcm_equilibrium_spacing(
        25.0, 5.0, LcmParams(**{**LCM_VALUES, "desired_speed": 30.0, "jam_distance": 0.0})
    ) / 25 == pytest.approx(3.35, abs=0.005)


# a follower's and its leader's speeds and accelerations, as the finite-difference tests draw them
MOTION = dict(v=st.floats(1.0, 30.0), dv=st.floats(-8.0, 8.0), a=st.floats(-4.0, 2.0), a_l=st.floats(-4.0, 2.0))


def _finite_difference(model, v, v_l, a, a_l, s, params, h=1e-6):
    """d/dt of the model response along the motion (v' = a, v_l' = a_l, s' = v_l - v)."""
    ahead = model(v + a * h, v_l + a_l * h, s + (v_l - v) * h, 5.0, params)
    behind = model(v - a * h, v_l - a_l * h, s - (v_l - v) * h, 5.0, params)
    return (ahead - behind) / (2 * h)


@settings(max_examples=200, deadline=None)
@given(
    **MOTION,
    s=st.floats(12.0, 150.0),
    s1=st.floats(0.0, 15.0),
)
def test_analytic_jerk_matches_finite_difference(v, dv, a, a_l, s, s1):
    v_l = max(v + dv, 0.0)
    idm = IdmParams(**{**IDM_VALUES, "s1": s1})
    dynamic = v * 1.6 + v * (v - v_l) / (2 * math.sqrt(0.73 * 1.67))
    assume(abs(dynamic) >= 1e-3)  # the max(0, .) kink: derivative undefined there
    fd = _finite_difference(cf.idm_acceleration, v, v_l, a, a_l, s, idm)
    assert float(cf.idm_jerk(v, v_l, a, a_l, s, 5.0, idm)) == pytest.approx(float(fd), rel=1e-4, abs=1e-5)


@settings(max_examples=200, deadline=None)
@given(
    **MOTION,
    s=st.floats(12.0, 150.0),
)
def test_lcm_analytic_jerk_matches_finite_difference(v, dv, a, a_l, s):
    v_l = max(v + dv, 0.0)
    assume(abs(cf.lcm_desired_spacing(v, v_l, 5.0, LCM)) >= 1e-2)  # s* -> 0: the exp term's kink
    fd = _finite_difference(cf.lcm_acceleration, v, v_l, a, a_l, s, LCM)
    assert float(cf.lcm_jerk(v, v_l, a, a_l, s, 5.0, LCM)) == pytest.approx(float(fd), rel=1e-4, abs=1e-5)


@settings(max_examples=300, deadline=None)
@given(
    v=st.floats(0.0, 40.0),
    v_l=st.floats(0.0, 40.0),
    s=st.floats(5.5, 500.0),
    s1=st.floats(0.0, 15.0),
    tau=st.floats(0.0, 3.0),
)
def test_vectorised_kernels_equal_scalar_reference(v, v_l, s, s1, tau):
    lcm = LcmParams(**{**LCM_VALUES, "reaction_time": tau})
    idm = IdmParams(**{**IDM_VALUES, "s1": s1})
    assert float(cf.lcm_acceleration(v, v_l, s, 5.0, lcm)) == pytest.approx(
        cf.lcm_acceleration_scalar(v, v_l, s, 5.0, lcm), rel=1e-12, abs=1e-12
    )
    assert float(cf.idm_acceleration(v, v_l, s, 5.0, idm)) == pytest.approx(
        cf.idm_acceleration_scalar(v, v_l, s, 5.0, idm), rel=1e-12, abs=1e-12
    )
    a, a_l = 0.3 * (v_l - v) / 10, -0.4
    assert float(cf.lcm_jerk(v, v_l, a, a_l, s, 5.0, lcm)) == pytest.approx(
        cf.lcm_jerk_scalar(v, v_l, a, a_l, s, 5.0, lcm), rel=1e-9, abs=1e-9
    )
    assert float(cf.idm_jerk(v, v_l, a, a_l, s, 5.0, idm)) == pytest.approx(
        cf.idm_jerk_scalar(v, v_l, a, a_l, s, 5.0, idm), rel=1e-9, abs=1e-9
    )
    out = cf.idm_acceleration(np.array([v, v]), np.array([v_l, v_l]), np.array([s, np.inf]), 5.0, idm)
    assert np.all(np.isfinite(out))


# ---------------------------------------------------------------- ACC (IDM + CAH, Kesting et al. 2010)

COOLNESS = 0.99


def test_acc_hand_computed_cut_in():
    """The demo's cut-in: vehicle 11 (AV, 25 m/s) gets AV_LC (20 m/s, a = 0) 15 m ahead (net gap).

    IDM: s* = 2 + 40 + 125 / (2 sqrt(0.73 * 1.67)) = 98.606 m, a = 0.73 (1 - (25/31)^4 - (98.606/15)^2)
    = -31.12 m/s^2. CAH (second case, a~ = min(0, 0.73) = 0): -(25 - 20)^2 / (2 * 15) = -0.8333.
    ACC: 0.01 (-31.125) + 0.99 (-0.8333 + 1.67 tanh((-31.125 + 0.8333) / 1.67)) = -2.7895 m/s^2.
    """
    spacing = 15.0 + 5.0
    a_idm = float(cf.idm_acceleration(25.0, 20.0, spacing, 5.0, IDM))
    assert a_idm == pytest.approx(-31.1248, abs=1e-4)
    assert cf.cah_acceleration_scalar(25.0, 20.0, 0.0, 15.0, 0.73) == pytest.approx(-25 / 30)
    expected = 0.01 * a_idm + 0.99 * (-25 / 30 + 1.67 * math.tanh((a_idm + 25 / 30) / 1.67))
    assert expected == pytest.approx(-2.7895, abs=1e-4)
    assert float(cf.acc_acceleration(25.0, 20.0, 0.0, spacing, 5.0, IDM, COOLNESS)) == pytest.approx(
        expected, rel=1e-12
    )
    assert float(cf.acc_acceleration(25.0, 20.0, 0.0, spacing, 5.0, IDM, 0.0)) == a_idm  # c = 0: IDM exactly
    # the leader stops first (v_l (v - v_l) <= -2 s a~): first case v^2 a~ / (v_l^2 - 2 s a~)
    assert cf.cah_acceleration_scalar(20.0, 10.0, -2.0, 30.0, 0.73) == pytest.approx(400 * -2 / (100 + 120))


@pytest.mark.parametrize("v", [5.0, 15.0, 25.0])
def test_acc_equals_idm_in_steady_following(v):
    gap = cf.idm_equilibrium_gap(v, IDM)
    for spacing in (gap + 5.0, 1.3 * gap + 5.0, 3 * gap + 5.0):  # at and beyond the equilibrium: IDM >= CAH
        idm = float(cf.idm_acceleration(v, v, spacing, 5.0, IDM))
        assert float(cf.acc_acceleration(v, v, 0.0, spacing, 5.0, IDM, COOLNESS)) == idm
    assert abs(float(cf.acc_acceleration(v, v, 0.0, gap + 5.0, 5.0, IDM, COOLNESS))) < 1e-12


@settings(max_examples=300, deadline=None)
@given(
    **MOTION,
    seen=st.floats(-4.0, 1.0),
    s=st.floats(8.0, 150.0),
)
def test_acc_jerk_matches_finite_difference_and_scalar_reference(v, dv, a, a_l, seen, s):
    """d/dt of the ACC acceleration along the motion, the CAH's leader acceleration held."""
    v_l = max(v + dv, 0.0)
    gap = s - 5.0
    dynamic = v * 1.6 + v * (v - v_l) / (2 * math.sqrt(0.73 * 1.67))
    a_eff = min(seen, 0.73)
    switch = v_l * (v - v_l) + 2 * gap * a_eff  # the CAH's two cases meet where this is 0
    assume(abs(dynamic) > 1e-3 and abs(switch) > 1e-2 and abs(v - v_l) > 1e-3)

    def accel(v_, v_l_, s_, _length, _p):
        return cf.acc_acceleration(v_, v_l_, seen, s_, 5.0, IDM, COOLNESS)

    fd = float(_finite_difference(accel, v, v_l, a, a_l, s, IDM))
    got = float(cf.acc_jerk(v, v_l, a, a_l, seen, s, 5.0, IDM, COOLNESS))
    assert got == pytest.approx(fd, rel=1e-4, abs=1e-5)
    assert got == pytest.approx(cf.acc_jerk_scalar(v, v_l, a, a_l, seen, s, 5.0, IDM, COOLNESS), rel=1e-9, abs=1e-9)
    assert float(accel(v, v_l, s, 5.0, IDM)) == pytest.approx(
        cf.acc_acceleration_scalar(v, v_l, seen, s, 5.0, IDM, COOLNESS), rel=1e-12, abs=1e-12
    )


def test_scalar_references_at_their_branches_hand_computed():
    """The plain-Python references where their branches meet (found by mutation testing:
    the kernels' equality tests never drew these points)."""
    idm = IdmParams(**IDM_VALUES)
    # free road: no interaction term, and the jerk is the free term's alone
    assert cf.idm_acceleration_scalar(20.0, 0.0, math.inf, 5.0, idm) == pytest.approx(0.73 * (1 - (20 / 31) ** 4))
    free_rate = 4 * (20 / 31) ** 3 * 0.5 / 31
    assert cf.idm_jerk_scalar(20.0, 0.0, 0.5, 0.0, math.inf, 5.0, idm) == pytest.approx(-0.73 * free_rate)
    # LCM with s* = 0 exactly (standing, no standstill gap): no exponential term, no division
    lcm0 = LcmParams(**{**LCM_VALUES, "jam_distance": 0.0})
    assert cf.lcm_acceleration_scalar(0.0, 0.0, 2.0, 0.0, lcm0) == pytest.approx(5.0)
    assert cf.lcm_jerk_scalar(0.0, 0.0, 0.3, 0.0, 2.0, 0.0, lcm0) == pytest.approx(-5.0 * 0.3 / 33)
    # s* = 0.5 m (0 < s* < 1): the exponential term applies
    small = LcmParams(**{**LCM_VALUES, "jam_distance": 0.0, "decel": 1e12})
    s_star = 0.5 + 0.25 / 2e12
    assert cf.lcm_acceleration_scalar(0.5, 0.0, 2.0, 0.0, small) == pytest.approx(
        5.0 * (1 - 0.5 / 33 - math.exp(1 - 2.0 / s_star))
    )
    e = math.exp(1 - 2.0 / s_star)
    rate = 0.5 * 0.3 / 1e12 + 0.3 * 1.0
    assert cf.lcm_jerk_scalar(0.5, 0.0, 0.3, 0.0, 2.0, 0.0, small) == pytest.approx(
        5.0 * (-0.3 / 33 + e * ((0.0 - 0.5) * s_star - 2.0 * rate) / s_star**2)
    )
    # CAH (Kesting et al. 2010, eq. 2.3) on both sides of its conditions
    cah = cf.cah_acceleration_scalar
    assert cah(10.0, 20.0, 1.0, 30.0, 2.0) == pytest.approx(100 / 340)  # v_l (v - v_l) <= -2 s a: first branch
    assert cah(10.0, 20.0, 1.0, 100.0, 2.0) == pytest.approx(100 / 200)  # the boundary belongs to it
    assert cah(0.1, 0.5, 1.0, 0.1, 2.0) == pytest.approx(0.01 / 0.05)  # v_l^2 - 2 s a = 0.05 > 0
    assert cah(0.5, 1.0, 0.2, 1.0, 2.0) == pytest.approx(0.25 * 0.2 / 0.6)  # v_l^2 - 2 s a = 0.6 < 1
    assert cah(0.0, 1.0, 0.5, 1.0, 2.0) == pytest.approx(0.5)  # v_l^2 = 2 s a: the second branch, no 0/0
    assert cah(20.0, 10.0, 3.0, 50.0, 2.0) == pytest.approx(2.0 - 100 / 100)  # faster follower, a capped at A


def test_parameter_sets_are_immutable():
    from dataclasses import FrozenInstanceError

    for params in (LcmParams(**LCM_VALUES), IdmParams(**IDM_VALUES)):
        with pytest.raises(FrozenInstanceError):
            params.max_accel = 1.0


def test_acc_jerk_in_the_cah_branch_matches_the_derivative_along_the_motion():
    """ACC blending in the CAH's first branch at a point where v_l^3 - 2 s a < 0 < v_l^2 - 2 s a."""
    idm = IdmParams(**IDM_VALUES)
    v, v_l, a, a_l_now, a_l, gap, length, c = 0.1, 0.5, -0.2, 0.1, 1.0, 0.1, 5.0, 0.99

    def accel(t):  # along the motion: the speeds change at a and a_l_now, the gap at v_l - v
        return cf.acc_acceleration_scalar(
            v + a * t,
            v_l + a_l_now * t,
            a_l,
            gap + length + (v_l - v) * t + 0.5 * (a_l_now - a) * t * t,
            length,
            idm,
            c,
        )

    h = 1e-6
    numeric = (accel(h) - accel(-h)) / (2 * h)
    analytic = cf.acc_jerk_scalar(v, v_l, a, a_l_now, a_l, gap + length, length, idm, c)
    assert analytic == pytest.approx(numeric, rel=1e-5)
    assert cf.idm_acceleration_scalar(v, v_l, gap + length, length, idm) < cf.cah_acceleration_scalar(
        v, v_l, a_l, gap, idm.max_accel
    )  # the blend is active here


def test_acc_jerk_at_the_cah_boundary_takes_the_first_branch():
    """At v_l (v - v_l) = -2 s a exactly (eq. 2.3's '<='), moving into the first branch: the
    rate is the one-sided derivative from that side (dyadic numbers: the equality is exact)."""
    idm = IdmParams(**IDM_VALUES)
    v, v_l, a, a_l_now, a_l, gap, length, c = 0.25, 1.0, -1.0, 0.0, 0.5, 0.75, 5.0, 0.99
    assert v_l * (v - v_l) == -2 * gap * a_l

    def accel(t):
        s = gap + (v_l - v) * t + 0.5 * (a_l_now - a) * t * t
        return cf.acc_acceleration_scalar(v + a * t, v_l + a_l_now * t, a_l, s + length, length, idm, c)

    h = 1e-6
    forward = (-3 * accel(0.0) + 4 * accel(h) - accel(2 * h)) / (2 * h)
    analytic = cf.acc_jerk_scalar(v, v_l, a, a_l_now, a_l, gap + length, length, idm, c)
    assert analytic == pytest.approx(forward, rel=1e-4)


def test_idm_equilibrium_gap_holds_speed_with_an_s1_term():
    """With s1 > 0 (the defaults have 0) the equilibrium gap is where IDM's acceleration is 0."""
    idm = IdmParams(**{**IDM_VALUES, "s1": 1.5})
    gap = cf.idm_equilibrium_gap(20.0, idm)
    s_star = 2.0 + 1.5 * math.sqrt(20 / 31) + 20 * 1.6
    assert gap == pytest.approx(s_star / math.sqrt(1 - (20 / 31) ** 4))
    assert cf.idm_acceleration_scalar(20.0, 20.0, gap + 5.0, 5.0, idm) == pytest.approx(0.0, abs=1e-12)


def test_acc_jerk_in_the_cah_first_branch_at_road_speed_and_below_the_gap_floor():
    """The CAH branch where v_l^2 - 2 s a > 0 >= 2 v_l - 2 s a (20 m/s), and with the gap below
    NET_GAP_FLOOR, where the CAH's s is held at the floor (its rate 0; IDM's gap still moves)."""
    slow = IdmParams(**{**IDM_VALUES, "desired_speed": 10.5})  # IDM near its desired speed: the blend is active
    c = 0.99

    def along(v, v_l, a, a_l_now, a_l, gap, length):
        def accel(t):
            s = gap + (v_l - v) * t + 0.5 * (a_l_now - a) * t * t
            return cf.acc_acceleration_scalar(v + a * t, v_l + a_l_now * t, a_l, s + length, length, slow, c)

        h = 1e-6
        return (accel(h) - accel(-h)) / (2 * h), cf.acc_jerk_scalar(
            v, v_l, a, a_l_now, a_l, gap + length, length, slow, c
        )

    numeric, analytic = along(10.0, 20.0, 0.1, 0.2, 1.0, 30.0, 5.0)
    assert cf.idm_acceleration_scalar(10.0, 20.0, 35.0, 5.0, slow) < cf.cah_acceleration_scalar(
        10.0, 20.0, 1.0, 30.0, 0.73
    )
    assert analytic == pytest.approx(numeric, rel=1e-5)
    # gap 5 mm < the 1 cm floor: the CAH's s is the floor whichever way the gap moves; IDM's
    # term is ~2e5 m/s^3 here, the CAH's share a few tenths: compared to 0.05 m/s^3 (FD: 0.003)
    numeric, analytic = along(0.1, 0.5, -0.2, 0.1, 1.0, 0.005, 5.0)
    assert analytic == pytest.approx(numeric, abs=0.05)
    # v = 0 with v_l^2 = 2 s a exactly: the CAH's second branch (no 0/0), rate 0 there
    jerk = cf.acc_jerk_scalar(0.0, 1.0, 0.0, 0.0, 0.5, 6.0, 5.0, IdmParams(**IDM_VALUES), c)
    rate_idm = cf.idm_jerk_scalar(0.0, 1.0, 0.0, 0.0, 6.0, 5.0, IdmParams(**IDM_VALUES))
    a_idm = cf.idm_acceleration_scalar(0.0, 1.0, 6.0, 5.0, IdmParams(**IDM_VALUES))
    sech2 = 1 - math.tanh((a_idm - 0.5) / 1.67) ** 2
    assert jerk == pytest.approx((1 - c) * rate_idm + c * sech2 * rate_idm)


def test_compiled_kernels_equal_the_references_at_the_branch_points():
    """The ufuncs the simulator runs, at the points where the references branch (s* = 0 and
    0 < s* < 1, free road, the CAH's boundaries) and past a collision (the capped exponent)."""
    idm, slow = IdmParams(**IDM_VALUES), IdmParams(**{**IDM_VALUES, "desired_speed": 10.5})
    lcm0 = LcmParams(**{**LCM_VALUES, "jam_distance": 0.0})
    small = LcmParams(**{**LCM_VALUES, "jam_distance": 0.0, "decel": 1e12})
    lcm_points = [(lcm0, 0.0, 0.0, 2.0, 0.0, 0.3), (small, 0.5, 0.0, 2.0, 0.0, 0.3), (lcm0, 5.0, 5.0, -300.0, 0.0, 0.1)]
    for p, v, v_l, spacing, length, a in lcm_points:
        assert cf.lcm_acceleration(v, v_l, spacing, length, p) == pytest.approx(
            cf.lcm_acceleration_scalar(v, v_l, spacing, length, p), rel=1e-12
        )
        assert cf.lcm_jerk(v, v_l, a, 0.0, spacing, length, p) == pytest.approx(
            cf.lcm_jerk_scalar(v, v_l, a, 0.0, spacing, length, p), rel=1e-12
        )
    # no leader (spacing inf): the free term's rate alone, no 0 * inf
    lcm = LcmParams(**LCM_VALUES)
    assert cf.lcm_jerk(20.0, 20.0, 0.4, 0.0, math.inf, 5.0, lcm) == pytest.approx(-5.0 * 0.4 / 33, rel=1e-12)
    # past a collision the exponent is capped at LCM_EXPONENT_CAP = 50
    past = cf.lcm_acceleration(5.0, 5.0, -300.0, 0.0, lcm0)  # exponent 1 + 300 / 5 = 61
    assert past == pytest.approx(5.0 * (1 - 5.0 / 33 - math.exp(50.0)), rel=1e-12)
    assert cf.idm_jerk(20.0, 0.0, 0.5, 0.0, math.inf, 5.0, idm) == pytest.approx(
        cf.idm_jerk_scalar(20.0, 0.0, 0.5, 0.0, math.inf, 5.0, idm)
    )
    acc_points = [(0.1, 0.5, -0.2, 0.1, 1.0, 5.1, idm), (10.0, 20.0, 0.1, 0.2, 1.0, 35.0, slow),
                  (0.25, 1.0, -1.0, 0.0, 0.5, 5.75, idm), (0.1, 0.5, -0.2, 0.1, 1.0, 5.005, slow),
                  (0.0, 1.0, 0.0, 0.0, 0.5, 6.0, idm)]  # fmt: skip
    for v, v_l, a, a_l_now, a_l, spacing, p in acc_points:
        assert cf.acc_acceleration(v, v_l, a_l, spacing, 5.0, p, 0.99) == pytest.approx(
            cf.acc_acceleration_scalar(v, v_l, a_l, spacing, 5.0, p, 0.99), rel=1e-12
        )
        assert cf.acc_jerk(v, v_l, a, a_l_now, a_l, spacing, 5.0, p, 0.99) == pytest.approx(
            cf.acc_jerk_scalar(v, v_l, a, a_l_now, a_l, spacing, 5.0, p, 0.99), rel=1e-12
        )


@pytest.mark.parametrize("net_gap", [0.0, -0.0])
def test_idm_at_contact_is_the_floors_hardest_braking_not_a_division_by_zero(net_gap):
    """Eq. 5 divides by the net gap: at contact (0, where the simulator holds a vehicle that
    reaches its leader) the compiled kernel raised ZeroDivisionError and the arrays gave -inf.
    Every form gives NET_GAP_FLOOR's value there (finite, far beyond any car's braking: the
    simulator bounds it), and its rate holds the gap."""
    idm = IdmParams(**IDM_VALUES)
    args = (10.0, 5.0, net_gap, 0.0)  # spacing = net gap: no rounding in s - l
    floor = cf.idm_acceleration_scalar(10.0, 5.0, NET_GAP_FLOOR, 0.0, idm)
    assert math.isfinite(floor) and floor < -1e5
    assert cf.idm_acceleration_scalar(*args, idm) == floor
    assert kernels.idm_response(*args, tuple(cf._idm_arguments(idm))) == pytest.approx(floor, rel=1e-12)
    assert cf.idm_acceleration(*(np.array([a]) for a in args), idm)[0] == pytest.approx(floor, rel=1e-12)
    jerk = cf.idm_jerk_scalar(10.0, 5.0, -9.0, 0.0, net_gap, 0.0, idm)
    array_jerk = cf.idm_jerk(*(np.array([a]) for a in (10.0, 5.0, -9.0, 0.0, net_gap)), 0.0, idm)[0]
    assert math.isfinite(jerk) and array_jerk == pytest.approx(jerk, rel=1e-12)
    # by hand (s1 = 0): A [-delta (v/v0)^(delta-1) a/v0 - 2 (s*/g) s*' / g] at g = the floor, no g' term
    v, v_l, a, p = 10.0, 5.0, -9.0, idm
    root_ab = 2 * math.sqrt(p.max_accel * p.comfort_decel)
    s_star = p.jam_distance + v * p.time_headway + v * (v - v_l) / root_ab
    s_star_rate = a * p.time_headway + (a * (v - v_l) + v * a) / root_ab
    free = p.delta * (v / p.desired_speed) ** (p.delta - 1) * a / p.desired_speed
    g = NET_GAP_FLOOR
    assert jerk == pytest.approx(p.max_accel * (-free - 2 * (s_star / g) * s_star_rate / g), rel=1e-12)
    acc = cf.acc_acceleration_scalar(10.0, 5.0, 0.0, net_gap, 0.0, idm, 0.99)
    assert math.isfinite(acc) and acc < -1e3
