"""Car-following models of the paper, §III.A: LCM for human drivers, IDM for AVs.

Every kernel broadcasts over arrays of any shape, so the same code steps one platoon
(shape (n,)) and a whole planner population of platoons (shape (N, n)). A plain scalar
reference (`*_scalar`, one vehicle, `math` only) stands beside each kernel and is tested
equal to it.

Conventions: `spacing` is front-to-front (x_leader - x_follower, m); `inf` means no
leader. Jerk is the exact time derivative of the acceleration the model produces, given
the follower's and leader's accelerations (eq. 3-4 and 7-8 as printed drop terms; see
the notes on each function and docs/MODELS.md).

Each model is split into `*_parts` (the terms both the acceleration and its rate need,
computed once per step) and the acceleration and rate built from them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

Array = Any  # np.ndarray of any shape, or a float
LCM_EXPONENT_CAP = 50.0  # largest exponent of eq. 1's exp(1 - s/s*) that is evaluated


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


# ---------------------------------------------------------------- LCM (eq. 1-4)


def lcm_desired_spacing(v, v_leader, leader_length, p: LcmParams):
    """Eq. 2 plus a standstill gap: s* = v^2/(2b) - v_l^2/(2B) + v tau + l_leader + s_jam (m).

    With s_jam = 0 this is eq. 2 exactly; then s* -> l_leader at standstill, a zero
    standstill gap, and a driver with reaction delay overshoots into a leader that brakes
    to a stop (about 1 m at 4 m/s^2 with tau = 1 s). See docs/MODELS.md.
    """
    return (
        v * v / (2.0 * p.decel)
        - v_leader * v_leader / (2.0 * p.leader_decel)
        + v * p.reaction_time
        + leader_length
        + p.jam_distance
    )


@dataclass
class LcmParts:
    s_star: Array  # desired spacing, replaced by 1 where s* <= 0 (m)
    exp_term: Array  # exp(1 - s/s*), 0 where s* <= 0 or there is no leader


def lcm_parts(v, v_leader, spacing, leader_length, p: LcmParams) -> LcmParts:
    s_star = lcm_desired_spacing(v, v_leader, leader_length, p)
    positive = s_star > 0.0
    safe = np.where(positive, s_star, 1.0)
    # where s* <= 0 (a much faster leader) the term vanishes: its limit as s* -> 0+. Past a
    # collision (spacing < 0, e.g. a rejected planner candidate) the exponent has no bound:
    # capping it keeps the numbers finite (e^50 m/s^2 is as good as infinite braking)
    exponent = np.minimum(1.0 - spacing / safe, LCM_EXPONENT_CAP)
    return LcmParts(safe, np.where(positive, np.exp(exponent), 0.0))


def lcm_acceleration_from(parts: LcmParts, v, p: LcmParams):
    """Eq. 1: A [1 - v/v_desire - exp(1 - s/s*)]."""
    return p.max_accel * (1.0 - v / p.desired_speed - parts.exp_term)


def lcm_rate_from(parts: LcmParts, v, v_leader, a, a_leader, spacing, p: LcmParams):
    """Exact time derivative of eq. 1's response (eq. 3-4 corrected).

    A[-a/v_d + e (s' s* - s s*') / s*^2], s' = v_l - v, s*' = v a/b - v_l a_l/B + a tau.
    Eq. 3 as printed omits the s' term and eq. 4 the speed factors of its first two terms.
    """
    s_star_rate = v * a / p.decel - v_leader * a_leader / p.leader_decel + a * p.reaction_time
    # no leader: exp_term is 0, and spacing is replaced by 0 so that 0 * inf never occurs
    finite_spacing = np.where(parts.exp_term > 0.0, spacing, 0.0)
    spacing_rate = v_leader - v
    ratio_rate = (spacing_rate * parts.s_star - finite_spacing * s_star_rate) / (parts.s_star * parts.s_star)
    return p.max_accel * (-a / p.desired_speed + parts.exp_term * ratio_rate)


def lcm_acceleration(v, v_leader, spacing, leader_length, p: LcmParams):
    """Eq. 1: a(t + tau) = A [1 - v/v_desire - exp(1 - s/s*)], from the state at t.

    The reaction delay is applied by the caller (platoon.ReactionHistory): this is the
    response to the state it is given.
    """
    return lcm_acceleration_from(lcm_parts(v, v_leader, spacing, leader_length, p), v, p)


def lcm_jerk(v, v_leader, a, a_leader, spacing, leader_length, p: LcmParams):
    """Time derivative of `lcm_acceleration` along the motion (see `lcm_rate_from`)."""
    return lcm_rate_from(lcm_parts(v, v_leader, spacing, leader_length, p), v, v_leader, a, a_leader, spacing, p)


# ---------------------------------------------------------------- IDM (eq. 5-8)


@dataclass
class IdmParts:
    speed_ratio: Array  # v / v0
    speed_power: Array  # (v / v0)^(delta - 1)
    approach_rate: Array  # dv = v - v_l (m/s)
    dynamic: Array  # v T + v dv / (2 sqrt(A b)), before the max(0, .) (m)
    s_star: Array  # desired gap (m)
    gap: Array  # net gap s - l_leader, 1 where there is no leader (m)
    ratio: Array  # s*/gap, 0 where there is no leader


def idm_parts(v, v_leader, spacing, leader_length, p: IdmParams) -> IdmParts:
    """Eq. 6 with the approach rate dv = v - v_l.

    s* = s_jam + s1 sqrt(v/v0) + max(0, v T + v dv / (2 sqrt(A b))). The paper defines
    dv = v_j - v_i but uses it with a plus sign, which would widen the gap behind a faster
    leader; the IDM (Treiber et al. 2000) uses the approach rate v_i - v_j. The max(0, .)
    keeps s* >= s_jam + s1 sqrt(v/v0) when a much faster leader pulls away (Treiber & Kesting).
    """
    speed_ratio = np.maximum(v, 0.0) / p.desired_speed
    approach_rate = v - v_leader
    dynamic = v * p.time_headway + v * approach_rate / p.root_ab
    s_star = p.jam_distance + p.s1 * np.sqrt(speed_ratio) + np.maximum(dynamic, 0.0)
    has_leader = np.isfinite(spacing)
    gap = np.where(has_leader, spacing - leader_length, 1.0)
    ratio = np.where(has_leader, s_star / gap, 0.0)
    return IdmParts(speed_ratio, speed_ratio ** (p.delta - 1.0), approach_rate, dynamic, s_star, gap, ratio)


def idm_acceleration_from(parts: IdmParts, p: IdmParams):
    """Eq. 5: A [1 - (v/v0)^delta - (s*/(s - l_leader))^2]."""
    return p.max_accel * (1.0 - parts.speed_power * parts.speed_ratio - parts.ratio * parts.ratio)


def idm_rate_from(parts: IdmParts, v, a, a_leader, p: IdmParams):
    """Exact time derivative of eq. 5 (eq. 7-8 corrected).

    A[-delta (v/v0)^(delta-1) a/v0 - 2 (s*/g) (s*' + (s*/g) dv) / g], with g' = -dv and
    s*' = s1 a / (2 sqrt(v v0)) + [dynamic > 0] (a T + (a dv + v (a - a_l)) / (2 sqrt(A b))).
    Eq. 8 as printed uses the jerk and a^2 where the acceleration and dv' belong. The s1
    term's rate is unbounded at v = 0 and taken as 0 there (a standing vehicle).
    """
    moving = v > 0.0
    s1_rate = np.where(moving, p.s1 * a / (2.0 * np.sqrt(np.where(moving, v, 1.0) * p.desired_speed)), 0.0)
    dynamic_rate = np.where(
        parts.dynamic > 0.0,
        a * p.time_headway + (a * parts.approach_rate + v * (a - a_leader)) / p.root_ab,
        0.0,
    )
    interaction = 2.0 * parts.ratio * (s1_rate + dynamic_rate + parts.ratio * parts.approach_rate) / parts.gap
    free = p.delta * parts.speed_power * a / p.desired_speed
    return p.max_accel * (-free - interaction)


def idm_acceleration(v, v_leader, spacing, leader_length, p: IdmParams):
    """Eq. 5: a = A [1 - (v/v0)^delta - (s*/(s - l_leader))^2], net gap s - l_leader."""
    return idm_acceleration_from(idm_parts(v, v_leader, spacing, leader_length, p), p)


def idm_jerk(v, v_leader, a, a_leader, spacing, leader_length, p: IdmParams):
    """Time derivative of `idm_acceleration` along the motion (see `idm_rate_from`)."""
    return idm_rate_from(idm_parts(v, v_leader, spacing, leader_length, p), v, a, a_leader, p)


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
    interaction = (s_star / (spacing - leader_length)) ** 2 if math.isfinite(spacing) else 0.0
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
    s1_rate = p.s1 * a / (2 * math.sqrt(v * p.desired_speed)) if v > 0 else 0.0
    dynamic_rate = a * p.time_headway + (a * dv + v * (a - a_leader)) / root_ab if dynamic > 0 else 0.0
    ratio = s_star / gap
    return p.max_accel * (-free - 2 * ratio * (s1_rate + dynamic_rate + ratio * dv) / gap)


# ---------------------------------------------------------------- equilibria


def idm_equilibrium_gap(v: float, p: IdmParams) -> float:
    """Net gap at which IDM holds speed v behind a leader at v: s*(v, 0) / sqrt(1 - (v/v0)^delta)."""
    s_star = p.jam_distance + p.s1 * math.sqrt(v / p.desired_speed) + v * p.time_headway
    return s_star / math.sqrt(1.0 - (v / p.desired_speed) ** p.delta)


def lcm_equilibrium_spacing(v: float, leader_length: float, p: LcmParams) -> float:
    """Front-to-front spacing at which LCM holds speed v: s*(1 - ln(1 - v/v_desire)) (a = 0 in eq. 1)."""
    return _lcm_desired_spacing_scalar(v, v, leader_length, p) * (1.0 - math.log(1.0 - v / p.desired_speed))
