"""Car-following models of the paper, §III.A: LCM for human drivers, IDM for AVs, and the
ACC model (IDM + constant-acceleration heuristic, Kesting, Treiber & Helbing 2010) for AVs
that should not over-react to a cut-in.

The array functions here broadcast over any shapes and run the compiled kernels of
vehicle_sim.kernels (the one implementation, which the platoon step also runs). A plain
scalar reference (`*_scalar`, one vehicle, `math` only) stands beside each and is tested
equal to it.

Conventions: `spacing` is front-to-front (x_leader - x_follower, m); `inf` means no
leader. Jerk is the exact time derivative of the acceleration the model produces, given
the follower's and leader's accelerations (eq. 3-4 and 7-8 as printed drop terms; see
the notes on each function and docs/MODELS.md).

"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from vehicle_sim import kernels
from vehicle_sim.kernels import LCM_EXPONENT_CAP, NET_GAP_FLOOR

Array = Any  # np.ndarray of any shape, or a float


@dataclass(frozen=True)
class LcmParams:
    """LCM parameters (eq. 1-2), floats or per-vehicle arrays."""

    max_accel: Array  # A (m/s^2)
    desired_speed: Array  # v_desire (m/s)
    decel: Array  # b, maximum confident deceleration (m/s^2)
    leader_decel: Array  # B, estimate of the leader's deceleration (m/s^2)
    reaction_time: Array  # tau (s)
    jam_distance: Array  # standstill gap added to s* (m); 0 = eq. 2 as printed


@dataclass(frozen=True)
class IdmParams:  # frozen: cached_property still works through the instance __dict__
    """IDM parameters (eq. 5-6), floats or per-vehicle arrays."""

    max_accel: Array  # A (m/s^2)
    desired_speed: Array  # v0 (m/s)
    comfort_decel: Array  # b = a_conf (m/s^2)
    time_headway: Array  # T (s)
    jam_distance: Array  # s_jam (m)
    s1: Array  # speed-dependent minimum-spacing term (m)
    delta: Array  # acceleration exponent (-)

    @cached_property
    def root_ab(self) -> Array:
        """2 sqrt(A b), the denominator of eq. 6's braking term (m/s^2)."""
        return 2.0 * np.sqrt(np.multiply(self.max_accel, self.comfort_decel))


# ---------------------------------------------------------------- arrays (the compiled kernels)


def lcm_desired_spacing(v, v_leader, leader_length, p: LcmParams):
    """Eq. 2 plus a standstill gap: s* = v^2/(2b) - v_l^2/(2B) + v tau + l_leader + s_jam (m).

    With s_jam = 0 this is eq. 2 exactly; then s* -> l_leader at standstill, a zero
    standstill gap, and a driver with reaction delay overshoots into a leader that brakes
    to a stop (about 1 m at 4 m/s^2 with tau = 1 s). See docs/MODELS.md.
    """
    return kernels.lcm_desired_spacing(
        v, v_leader, leader_length, p.decel, p.leader_decel, p.reaction_time, p.jam_distance
    )


def _lcm_arguments(p: LcmParams) -> tuple:
    return p.max_accel, p.desired_speed, p.decel, p.leader_decel, p.reaction_time, p.jam_distance


def _idm_arguments(p: IdmParams) -> tuple:
    return p.max_accel, p.desired_speed, p.time_headway, p.jam_distance, p.s1, p.delta, p.root_ab


def lcm_acceleration(v, v_leader, spacing, leader_length, p: LcmParams):
    """Eq. 1: a(t + tau) = A [1 - v/v_desire - exp(1 - s/s*)], from the state at t.

    The reaction delay is applied by the caller (platoon.ReactionHistory): this is the
    response to the state it is given. Where s* <= 0 (a much faster leader) the exponential
    term vanishes (its limit as s* -> 0+); past a collision the exponent is capped.
    """
    return kernels.lcm_response_array(v, v_leader, spacing, leader_length, *_lcm_arguments(p))


def lcm_jerk(v, v_leader, a, a_leader, spacing, leader_length, p: LcmParams):
    """Exact time derivative of `lcm_acceleration` along the motion (eq. 3-4 corrected).

    A[-a/v_d + e (s' s* - s s*') / s*^2], s' = v_l - v, s*' = v a/b - v_l a_l/B + a tau.
    Eq. 3 as printed omits the s' term and eq. 4 the speed factors of its first two terms.
    """
    return kernels.lcm_rate_array(v, v_leader, a, a_leader, spacing, leader_length, *_lcm_arguments(p))


def idm_acceleration(v, v_leader, spacing, leader_length, p: IdmParams):
    """Eq. 5: a = A [1 - (v/v0)^delta - (s*/(s - l_leader))^2], net gap s - l_leader.

    Eq. 6 with the approach rate dv = v - v_l: s* = s_jam + s1 sqrt(v/v0) + max(0, v T + v
    dv / (2 sqrt(A b))). The paper defines dv = v_j - v_i but uses it with a plus sign,
    which would widen the gap behind a faster leader; the IDM (Treiber et al. 2000) uses
    the approach rate v_i - v_j. The max(0, .) keeps s* >= s_jam + s1 sqrt(v/v0) when a
    much faster leader pulls away (Treiber & Kesting).
    """
    return kernels.idm_response_array(v, v_leader, spacing, leader_length, *_idm_arguments(p))


def idm_jerk(v, v_leader, a, a_leader, spacing, leader_length, p: IdmParams):
    """Exact time derivative of `idm_acceleration` along the motion (eq. 7-8 corrected).

    A[-delta (v/v0)^(delta-1) a/v0 - 2 (s*/g) (s*' + (s*/g) dv) / g], with g' = -dv and
    s*' = s1 a / (2 sqrt(v v0)) + [dynamic > 0] (a T + (a dv + v (a - a_l)) / (2 sqrt(A b))).
    Eq. 8 as printed uses the jerk and a^2 where the acceleration and dv' belong. The s1
    term's rate is unbounded at v = 0 and taken as 0 there (a standing vehicle).
    """
    return kernels.idm_rate_array(v, v_leader, a, a_leader, spacing, leader_length, *_idm_arguments(p))


def acc_acceleration(v, v_leader, a_leader, spacing, leader_length, p: IdmParams, coolness):
    """ACC (Kesting, Treiber & Helbing 2010, "Enhanced intelligent driver model to access the
    impact of driving strategies on traffic capacity", Phil. Trans. R. Soc. A 368, eq. 2.3-2.5).

    a_CAH = v^2 a~ / (v_l^2 - 2 s a~) if v_l (v - v_l) <= -2 s a~, else a~ - (v - v_l)^2 [v > v_l] / (2 s),
    a~ = min(a_l, A), s the net gap; a_ACC = a_IDM if a_IDM >= a_CAH, else
    (1 - c) a_IDM + c [a_CAH + b tanh((a_IDM - a_CAH) / b)]. With c = 0.99 (the paper's value)
    a vehicle cut in on at a reasonable time to collision brakes by a few m/s^2 where IDM
    asks for tens; in steady following a_ACC = a_IDM. `a_leader` is the leader's latest
    acceleration (in the simulator: the one it applied over the last step).
    """
    return kernels.acc_response_array(
        v, v_leader, a_leader, spacing, leader_length, *_idm_arguments(p), p.comfort_decel, coolness
    )


def acc_jerk(v, v_leader, a, a_leader_now, a_leader, spacing, leader_length, p: IdmParams, coolness):
    """Time derivative of `acc_acceleration` along the motion (v' = a, v_l' = a_leader_now,
    s' = v_l - v) with the CAH's leader acceleration a~ held constant, as the heuristic assumes."""
    return kernels.acc_rate_array(
        v, v_leader, a, a_leader_now, a_leader, spacing, leader_length, *_idm_arguments(p), p.comfort_decel, coolness
    )


# ---------------------------------------------------------------- scalar references


def _lcm_desired_spacing_scalar(v: float, v_leader: float, leader_length: float, p: LcmParams) -> float:
    """Eq. 2 (plus the standstill gap) for one vehicle, written out for the references."""
    return (
        v * v / (2 * p.decel)
        - v_leader * v_leader / (2 * p.leader_decel)
        + v * p.reaction_time
        + leader_length
        + (p.jam_distance)
    )


def lcm_acceleration_scalar(v: float, v_leader: float, spacing: float, leader_length: float, p: LcmParams) -> float:
    """One vehicle, plain math: reference for `lcm_acceleration`."""
    s_star = _lcm_desired_spacing_scalar(v, v_leader, leader_length, p)
    exp_term = math.exp(min(1 - spacing / s_star, LCM_EXPONENT_CAP)) if s_star > 0 and math.isfinite(spacing) else 0.0
    return p.max_accel * (1 - v / p.desired_speed - exp_term)


def idm_acceleration_scalar(v: float, v_leader: float, spacing: float, leader_length: float, p: IdmParams) -> float:
    """One vehicle, plain math: reference for `idm_acceleration`."""
    dynamic = v * p.time_headway + v * (v - v_leader) / (2 * math.sqrt(p.max_accel * p.comfort_decel))
    s_star = p.jam_distance + p.s1 * math.sqrt(max(v, 0.0) / p.desired_speed) + max(dynamic, 0.0)
    gap = spacing - leader_length
    interaction = (s_star / (gap if gap != 0 else NET_GAP_FLOOR)) ** 2 if math.isfinite(spacing) else 0.0
    return p.max_accel * (1 - (v / p.desired_speed) ** p.delta - interaction)


def lcm_jerk_scalar(
    v: float, v_leader: float, a: float, a_leader: float, spacing: float, leader_length: float, p: LcmParams
) -> float:
    """One vehicle, plain math: reference for `lcm_jerk`."""
    s_star = _lcm_desired_spacing_scalar(v, v_leader, leader_length, p)
    if s_star <= 0 or not math.isfinite(spacing):
        return -p.max_accel * a / p.desired_speed
    e = math.exp(min(1 - spacing / s_star, LCM_EXPONENT_CAP))
    s_star_rate = v * a / p.decel - v_leader * a_leader / p.leader_decel + a * p.reaction_time
    return p.max_accel * (-a / p.desired_speed + e * ((v_leader - v) * s_star - spacing * s_star_rate) / s_star**2)


def idm_jerk_scalar(
    v: float, v_leader: float, a: float, a_leader: float, spacing: float, leader_length: float, p: IdmParams
) -> float:
    """One vehicle, plain math: reference for `idm_jerk`."""
    root_ab = 2 * math.sqrt(p.max_accel * p.comfort_decel)
    dv = v - v_leader
    dynamic = v * p.time_headway + v * dv / root_ab
    ratio_v = max(v, 0.0) / p.desired_speed
    free = p.delta * ratio_v ** (p.delta - 1) * a / p.desired_speed
    if not math.isfinite(spacing):
        return -p.max_accel * free
    s_star = p.jam_distance + p.s1 * math.sqrt(ratio_v) + max(dynamic, 0.0)
    gap = spacing - leader_length
    gap_closing = dv if gap != 0 else 0.0  # at contact the gap is held at the floor
    gap = gap if gap != 0 else NET_GAP_FLOOR
    s1_rate = p.s1 * a / (2 * math.sqrt(v * p.desired_speed)) if v > 0 else 0.0
    dynamic_rate = a * p.time_headway + (a * dv + v * (a - a_leader)) / root_ab if dynamic > 0 else 0.0
    ratio = s_star / gap
    return p.max_accel * (-free - 2 * ratio * (s1_rate + dynamic_rate + ratio * gap_closing) / gap)


def cah_acceleration_scalar(v: float, v_leader: float, a_leader: float, gap: float, max_accel: float) -> float:
    """One vehicle, plain math: the constant-acceleration heuristic (Kesting et al. 2010, eq. 2.3)."""
    s = max(gap, NET_GAP_FLOOR)
    a_eff = min(a_leader, max_accel)
    if v_leader * (v - v_leader) <= -2 * s * a_eff and v_leader**2 - 2 * s * a_eff > 0:
        return v * v * a_eff / (v_leader**2 - 2 * s * a_eff)
    return a_eff - max(v - v_leader, 0.0) ** 2 / (2 * s)


def acc_acceleration_scalar(
    v: float, v_leader: float, a_leader: float, spacing: float, leader_length: float, p: IdmParams, coolness: float
) -> float:
    """One vehicle, plain math: reference for `acc_acceleration`."""
    a_idm = idm_acceleration_scalar(v, v_leader, spacing, leader_length, p)
    if not math.isfinite(spacing):
        return a_idm
    a_cah = cah_acceleration_scalar(v, v_leader, a_leader, spacing - leader_length, p.max_accel)
    if a_idm >= a_cah:
        return a_idm
    b = p.comfort_decel
    return (1 - coolness) * a_idm + coolness * (a_cah + b * math.tanh((a_idm - a_cah) / b))


def acc_jerk_scalar(
    v: float,
    v_leader: float,
    a: float,
    a_leader_now: float,
    a_leader: float,
    spacing: float,
    leader_length: float,
    p: IdmParams,
    coolness: float,
) -> float:
    """One vehicle, plain math: reference for `acc_jerk`."""
    rate_idm = idm_jerk_scalar(v, v_leader, a, a_leader_now, spacing, leader_length, p)
    if not math.isfinite(spacing):
        return rate_idm
    gap = spacing - leader_length
    a_idm = idm_acceleration_scalar(v, v_leader, spacing, leader_length, p)
    a_cah = cah_acceleration_scalar(v, v_leader, a_leader, gap, p.max_accel)
    if a_idm >= a_cah:
        return rate_idm
    s = max(gap, NET_GAP_FLOOR)
    s_rate = v_leader - v if gap > NET_GAP_FLOOR else 0.0
    a_eff = min(a_leader, p.max_accel)
    if v_leader * (v - v_leader) <= -2 * s * a_eff and v_leader**2 - 2 * s * a_eff > 0:
        d = v_leader**2 - 2 * s * a_eff
        d_rate = 2 * v_leader * a_leader_now - 2 * s_rate * a_eff
        rate_cah = (2 * v * a * a_eff * d - v * v * a_eff * d_rate) / d**2
    elif v > v_leader:
        dv = v - v_leader
        rate_cah = -(dv * (a - a_leader_now) / s - dv * dv * s_rate / (2 * s * s))
    else:
        rate_cah = 0.0
    sech2 = 1 - math.tanh((a_idm - a_cah) / p.comfort_decel) ** 2
    return (1 - coolness) * rate_idm + coolness * (rate_cah + sech2 * (rate_idm - rate_cah))


# ---------------------------------------------------------------- equilibria


def idm_equilibrium_gap(v: float, p: IdmParams) -> float:
    """Net gap at which IDM holds speed v behind a leader at v: s*(v, 0) / sqrt(1 - (v/v0)^delta)."""
    s_star = p.jam_distance + p.s1 * math.sqrt(v / p.desired_speed) + v * p.time_headway
    return s_star / math.sqrt(1.0 - (v / p.desired_speed) ** p.delta)


def lcm_equilibrium_spacing(v: float, leader_length: float, p: LcmParams) -> float:
    """Front-to-front spacing at which LCM holds speed v: s*(1 - ln(1 - v/v_desire)) (a = 0 in eq. 1)."""
    return _lcm_desired_spacing_scalar(v, v, leader_length, p) * (1.0 - math.log(1.0 - v / p.desired_speed))
