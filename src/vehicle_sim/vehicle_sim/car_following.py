"""Car-following models of the paper, §III.A: LCM for human drivers, IDM for AVs.

Every kernel broadcasts over arrays of any shape, so the same code steps one platoon
(shape (n,)) and a whole planner population of platoons (shape (N, n)). A plain scalar
reference (`*_scalar`, one vehicle, `math` only) stands beside each kernel and is tested
equal to it.

Conventions: `spacing` is front-to-front (x_leader - x_follower, m); `inf` means no
leader. Jerk is the exact time derivative of the acceleration the model produces, given
the follower's and leader's accelerations (eq. 3-4 and 7-8 as printed drop terms; see
the notes on each function).
"""

from __future__ import annotations

import math

import numpy as np

ArrayLike = np.ndarray | float


def lcm_desired_spacing(v, v_leader, leader_length, decel, leader_decel, reaction_time, jam_distance):
    """Eq. 2 plus a standstill gap: s* = v^2/(2b) - v_l^2/(2B) + v*tau + l_leader + s_jam (m).

    With s_jam = 0 this is eq. 2 exactly; then s* -> l_leader at standstill, a zero
    standstill gap, and a driver with reaction delay overshoots into a leader that brakes
    to a stop (about 1 m at 4 m/s^2 with tau = 1 s). See docs/MODELS.md.
    """
    return (
        v * v / (2.0 * decel)
        - v_leader * v_leader / (2.0 * leader_decel)
        + v * reaction_time
        + leader_length
        + jam_distance
    )


def lcm_acceleration(
    v,
    v_leader,
    spacing,
    leader_length,
    max_accel,
    desired_speed,
    decel,
    leader_decel,
    reaction_time,
    jam_distance,
):
    """Eq. 1: a(t + tau) = A [1 - v/v_desire - exp(1 - s/s*)], from the state at t.

    The reaction delay is applied by the caller (platoon.ReactionHistory): this is the
    response to the state it is given. Where s* <= 0 (a much faster leader) the spacing
    term vanishes, the limit of exp(1 - s/s*) as s* -> 0+.
    """
    s_star = lcm_desired_spacing(v, v_leader, leader_length, decel, leader_decel, reaction_time, jam_distance)
    safe = np.where(s_star > 0.0, s_star, 1.0)
    exp_term = np.where(s_star > 0.0, np.exp(1.0 - spacing / safe), 0.0)
    return max_accel * (1.0 - v / desired_speed - exp_term)


def lcm_jerk(
    v,
    v_leader,
    a,
    a_leader,
    spacing,
    leader_length,
    max_accel,
    desired_speed,
    decel,
    leader_decel,
    reaction_time,
    jam_distance,
):
    """Time derivative of eq. 1's response (eq. 3-4, corrected).

    d/dt A[1 - v/v_d - e^(1 - s/s*)] = A[-a/v_d + e^(1 - s/s*) (s' s* - s s*') / s*^2]
    with s' = v_l - v and s*' = v a / b - v_l a_l / B + a tau. Eq. 3 as printed omits
    the s' term and eq. 4 the speed factors of the first two terms.
    """
    s_star = lcm_desired_spacing(v, v_leader, leader_length, decel, leader_decel, reaction_time, jam_distance)
    safe = np.where(s_star > 0.0, s_star, 1.0)
    exp_term = np.where(s_star > 0.0, np.exp(1.0 - spacing / safe), 0.0)
    s_star_rate = v * a / decel - v_leader * a_leader / leader_decel + a * reaction_time
    spacing_rate = np.where(np.isfinite(spacing), v_leader - v, 0.0)
    spacing_finite = np.where(np.isfinite(spacing), spacing, 0.0)
    return max_accel * (
        -a / desired_speed + exp_term * (spacing_rate * safe - spacing_finite * s_star_rate) / (safe * safe)
    )


def idm_desired_gap(v, v_leader, max_accel, desired_speed, comfort_decel, time_headway, jam_distance, s1):
    """Eq. 6 with the approach rate dv = v - v_l (m).

    s* = s_jam + s1 sqrt(v/v0) + max(0, v T + v dv / (2 sqrt(A b))). The paper defines
    dv = v_j - v_i but uses it with a plus sign, which would widen the gap behind a faster
    leader; the IDM (Treiber et al. 2000) uses the approach rate v_i - v_j. The max(0, .)
    keeps s* >= s_jam + s1 sqrt(v/v0) when a much faster leader pulls away (Treiber & Kesting).
    """
    dynamic = v * time_headway + v * (v - v_leader) / (2.0 * np.sqrt(max_accel * comfort_decel))
    return jam_distance + s1 * np.sqrt(np.maximum(v, 0.0) / desired_speed) + np.maximum(dynamic, 0.0)


def idm_acceleration(
    v,
    v_leader,
    spacing,
    leader_length,
    max_accel,
    desired_speed,
    comfort_decel,
    time_headway,
    jam_distance,
    s1,
    delta,
):
    """Eq. 5: a = A [1 - (v/v0)^delta - (s*/(s - l_leader))^2], net gap s - l_leader."""
    s_star = idm_desired_gap(v, v_leader, max_accel, desired_speed, comfort_decel, time_headway, jam_distance, s1)
    gap = spacing - leader_length
    return max_accel * (1.0 - (v / desired_speed) ** delta - (s_star / gap) ** 2)


def idm_jerk(
    v,
    v_leader,
    a,
    a_leader,
    spacing,
    leader_length,
    max_accel,
    desired_speed,
    comfort_decel,
    time_headway,
    jam_distance,
    s1,
    delta,
):
    """Time derivative of eq. 5 (eq. 7-8, corrected).

    d/dt = A[-delta (v/v0)^(delta-1) a/v0 - 2 (s*/g) (s*' g - s* g') / g^2], g = s - l_l,
    g' = v_l - v, s*' = s1 a / (2 sqrt(v v0)) + [dynamic > 0] (a T + (a dv + v (a - a_l)) / (2 sqrt(A b))).
    Eq. 8 as printed uses the jerk and a^2 where the acceleration and dv' belong.
    """
    root_ab = 2.0 * np.sqrt(max_accel * comfort_decel)
    dv = v - v_leader
    dynamic = v * time_headway + v * dv / root_ab
    s_star = jam_distance + s1 * np.sqrt(np.maximum(v, 0.0) / desired_speed) + np.maximum(dynamic, 0.0)
    positive_v = v > 0.0
    s1_rate = np.where(positive_v, s1 * a / (2.0 * np.sqrt(np.where(positive_v, v, 1.0) * desired_speed)), 0.0)
    dynamic_rate = np.where(dynamic > 0.0, a * time_headway + (a * dv + v * (a - a_leader)) / root_ab, 0.0)
    s_star_rate = s1_rate + dynamic_rate
    finite = np.isfinite(spacing)
    gap = np.where(finite, spacing - leader_length, 1.0)
    gap_rate = v_leader - v
    interaction = np.where(finite, 2.0 * (s_star / gap) * (s_star_rate * gap - s_star * gap_rate) / (gap * gap), 0.0)
    free = delta * (np.maximum(v, 0.0) / desired_speed) ** (delta - 1.0) * a / desired_speed
    return max_accel * (-free - interaction)


# ---------------------------------------------------------------- scalar references


def lcm_acceleration_scalar(
    v,
    v_leader,
    spacing,
    leader_length,
    max_accel,
    desired_speed,
    decel,
    leader_decel,
    reaction_time,
    jam_distance,
):
    """One vehicle, plain math: reference for `lcm_acceleration`."""
    s_star = (
        v * v / (2 * decel)
        - v_leader * v_leader / (2 * leader_decel)
        + v * reaction_time
        + leader_length
        + jam_distance
    )
    exp_term = math.exp(1 - spacing / s_star) if s_star > 0 and math.isfinite(spacing) else 0.0
    return max_accel * (1 - v / desired_speed - exp_term)


def idm_acceleration_scalar(
    v,
    v_leader,
    spacing,
    leader_length,
    max_accel,
    desired_speed,
    comfort_decel,
    time_headway,
    jam_distance,
    s1,
    delta,
):
    """One vehicle, plain math: reference for `idm_acceleration`."""
    dynamic = v * time_headway + v * (v - v_leader) / (2 * math.sqrt(max_accel * comfort_decel))
    s_star = jam_distance + s1 * math.sqrt(max(v, 0.0) / desired_speed) + max(dynamic, 0.0)
    interaction = (s_star / (spacing - leader_length)) ** 2 if math.isfinite(spacing) else 0.0
    return max_accel * (1 - (v / desired_speed) ** delta - interaction)


# ---------------------------------------------------------------- equilibria


def idm_equilibrium_gap(v, desired_speed, time_headway, jam_distance, s1, delta):
    """Net gap at which IDM holds speed v behind a leader at v: s*(v, 0) / sqrt(1 - (v/v0)^delta)."""
    s_star = jam_distance + s1 * math.sqrt(v / desired_speed) + v * time_headway
    return s_star / math.sqrt(1.0 - (v / desired_speed) ** delta)


def lcm_equilibrium_spacing(v, leader_length, desired_speed, decel, leader_decel, reaction_time, jam_distance):
    """Front-to-front spacing at which LCM holds speed v: s*(1 - ln(1 - v/v_desire)) (a = 0 in eq. 1)."""
    s_star = v * v / (2 * decel) - v * v / (2 * leader_decel) + v * reaction_time + leader_length + jam_distance
    return s_star * (1.0 - math.log(1.0 - v / desired_speed))
