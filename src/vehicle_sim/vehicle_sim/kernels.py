"""Compiled (numba) car-following and platoon step: the one implementation of the models.

Every array entry point of vehicle_sim (the simulator's `platoon.step`, the warm-up, the
planner's predictions of a whole population) runs these functions; the plain-Python
references beside them (`car_following.*_scalar`, `scalar_platoon.ScalarPlatoon`) are tested
equal to them. Compiled, a step of a population of platoons is one call instead of some
seventy numpy calls, which is what a step of 60 x 5 vehicles used to cost.

Formulas (paper §III.A, with the corrections documented in docs/MODELS.md):
  LCM (eq. 1-2):  a = A [1 - v/v_d - exp(1 - s/s*)],  s* = v^2/(2b) - v_l^2/(2B) + v tau + l_l + s_jam
  IDM (eq. 5-6):  a = A [1 - (v/v0)^delta - (s*/(s - l_l))^2],
                  s* = s_jam + s1 sqrt(v/v0) + max(0, v T + v dv/(2 sqrt(A b)))
  ACC (Kesting, Treiber & Helbing 2010, eq. 2.3-2.5): IDM blended with the constant-
                  acceleration heuristic where IDM brakes harder than the CAH, coolness c
and their exact time derivatives (eq. 3-4 and 7-8 corrected) for the jerks.

Physical bound: every modelled vehicle's applied acceleration is the model's demand clipped
to [-emergency_decel, A] (SUMO bounds every car-following model by the vType's
emergencyDecel the same way); while clipped its jerk is 0. The demand is returned beside
the applied value so that callers can log emergency braking.

Conventions: `spacing` is front-to-front (m), inf without a leader (then v_l = v).

The helpers that take arrays are inlined into the loops (numba's `inline="always"`): a call
numba compiles on its own passes every array with a reference count taken and dropped, per
vehicle and step here, which cost two fifths of a prediction. Inlining changes no operation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import config, njit, prange, vectorize

from vehicle_sim.numba_threads import use_fork_safe_threads

use_fork_safe_threads()

LCM_EXPONENT_CAP = 50.0  # largest exponent of eq. 1's exp(1 - s/s*) that is evaluated
# model codes (vehicle_sim.parameters re-exports them): HV (LCM with reaction delay), AV (IDM), EXTERNAL
HV, AV, EXTERNAL = 0, 1, 2
# rows of the per-vehicle parameter table the step reads (DriverParams.kernel_table builds it)
P_MAX_ACCEL, P_DESIRED_SPEED, P_DECEL, P_LEADER_DECEL, P_REACTION_TIME = 0, 1, 2, 3, 4
P_TIME_HEADWAY, P_JAM_DISTANCE, P_S1, P_DELTA, P_ROOT_AB = 5, 6, 7, 8, 9  # IDM's b enters through 2 sqrt(A b)
P_COMFORT_DECEL, P_COOLNESS, P_EMERGENCY_DECEL = 10, 11, 12  # ACC's b and c (c = 0: plain IDM); the bound
PARAMETER_ROWS = 13
PART_SLOTS = 6  # what a step's responses hand their rates (`_step_row`): LCM 0-1, AV 2-5
# m: the net gap s the CAH's 1/s terms are evaluated at no less than, and IDM's (s*/s)^2 (eq. 5) at
# contact (s = 0, where it divides by zero: a vehicle held at contact); there the gap's rate is 0
NET_GAP_FLOOR = 0.01
_FLOAT = "float64"
_CACHE = True  # compiled code is cached beside the module (__pycache__), so only the first run compiles


# ---------------------------------------------------------------- LCM (eq. 1-4)


@njit(cache=_CACHE)
def lcm_desired_spacing(v, v_leader, leader_length, decel, leader_decel, reaction_time, jam_distance):
    """Eq. 2 plus a standstill gap: s* = v^2/(2b) - v_l^2/(2B) + v tau + l_leader + s_jam (m)."""
    return (
        v * v / (2.0 * decel) - v_leader * v_leader / (2.0 * leader_decel) + v * reaction_time + leader_length
    ) + jam_distance


# The compiled code may evaluate both sides of a condition (no side effects, as far as the
# compiler knows), so every branch is kept free of 0/0, inf - inf and 0 * inf: numpy would
# warn about them even where the result is not used. Hence the "safe" operands below.


@njit(cache=_CACHE)
def _lcm_exp_term(spacing, s_star):
    """exp(1 - s/s*), 0 where s* <= 0 (its limit as s* -> 0+) or without a leader; the
    exponent is capped past a collision (spacing < 0), where it has no bound."""
    safe_s_star = s_star if s_star > 0.0 else 1.0
    term = math.exp(min(1.0 - spacing / safe_s_star, LCM_EXPONENT_CAP))
    return term if s_star > 0.0 else 0.0


@njit(cache=_CACHE)
def _lcm_response_parts(v, v_leader, spacing, leader_length, lcm):
    """(`lcm_response`, s*, exp(1 - s/s*)): the response and the two parts its rate shares."""
    max_accel, desired_speed, decel, leader_decel, tau, jam = lcm
    s_star = lcm_desired_spacing(v, v_leader, leader_length, decel, leader_decel, tau, jam)
    exp_term = _lcm_exp_term(spacing, s_star)
    return max_accel * (1.0 - v / desired_speed - exp_term), s_star, exp_term


@njit(cache=_CACHE)
def lcm_response(v, v_leader, spacing, leader_length, lcm):
    """Eq. 1: the response A [1 - v/v_d - exp(1 - s/s*)] to the state it is given (the delay is
    the caller's); lcm = (A, v_d, b, B, tau, s_jam) as LcmParams orders them."""
    return _lcm_response_parts(v, v_leader, spacing, leader_length, lcm)[0]


@njit(cache=_CACHE)
def lcm_rate(v, v_leader, a, a_leader, spacing, leader_length, lcm):
    """Exact time derivative of eq. 1's response (eq. 3-4 corrected):
    A[-a/v_d + e (s' s* - s s*') / s*^2], s' = v_l - v, s*' = v a/b - v_l a_l/B + a tau."""
    _, s_star, exp_term = _lcm_response_parts(v, v_leader, spacing, leader_length, lcm)
    return _lcm_rate_given(v, v_leader, a, a_leader, spacing, lcm, s_star, exp_term)


@njit(cache=_CACHE)
def _lcm_rate_given(v, v_leader, a, a_leader, spacing, lcm, s_star, exp_term):
    """`lcm_rate` from the response's s* and exp term (`_lcm_response_parts`): one exp per step."""
    max_accel, desired_speed, decel, leader_decel, tau, _ = lcm
    safe_s_star = s_star if s_star > 0.0 else 1.0
    finite_spacing = spacing if exp_term > 0.0 else 0.0  # no leader: exp_term is 0, and no 0 * inf
    s_star_rate = v * a / decel - v_leader * a_leader / leader_decel + a * tau
    ratio_rate = ((v_leader - v) * safe_s_star - finite_spacing * s_star_rate) / (safe_s_star * safe_s_star)
    return max_accel * (-a / desired_speed + exp_term * ratio_rate)


# ---------------------------------------------------------------- IDM (eq. 5-8)


@njit(cache=_CACHE)
def idm_desired_gap(v, v_leader, speed_ratio, time_headway, jam_distance, s1, root_ab):
    """Eq. 6 with the approach rate dv = v - v_l: (s*, its dynamic term) where
    s* = s_jam + s1 sqrt(v/v0) + max(0, dynamic), dynamic = v T + v dv / (2 sqrt(A b))."""
    dynamic = v * time_headway + v * (v - v_leader) / root_ab
    return jam_distance + s1 * math.sqrt(speed_ratio) + max(dynamic, 0.0), dynamic


@njit(cache=_CACHE)
def _idm_power(v, idm):
    """(v/v0, (v/v0)^(delta-1)): the power is a libm pow call (delta need not be whole), the
    step's costliest operation, so the response hands it to its rate."""
    desired_speed, delta = idm[1], idm[5]
    speed_ratio = max(v, 0.0) / desired_speed
    return speed_ratio, speed_ratio ** (delta - 1.0)


@njit(cache=_CACHE)
def _idm_response_parts(v, v_leader, spacing, leader_length, idm):
    """(`idm_response`, (v/v0)^(delta-1)): the response and the power its rate shares."""
    max_accel, _, time_headway, jam, s1, _, root_ab = idm
    speed_ratio, power = _idm_power(v, idm)
    ratio = 0.0
    if spacing < math.inf:  # (not isfinite: compiled, it raises "invalid" on inf)
        s_star, _ = idm_desired_gap(v, v_leader, speed_ratio, time_headway, jam, s1, root_ab)
        gap = spacing - leader_length
        ratio = s_star / (gap if gap != 0.0 else NET_GAP_FLOOR)
    return max_accel * (1.0 - power * speed_ratio - ratio * ratio), power


@njit(cache=_CACHE)
def idm_response(v, v_leader, spacing, leader_length, idm):
    """Eq. 5: A [1 - (v/v0)^delta - (s*/(s - l_leader))^2], net gap s - l_leader (NET_GAP_FLOOR
    at contact, s = l_leader); idm = (A, v0, T, s_jam, s1, delta, 2 sqrt(A b))."""
    return _idm_response_parts(v, v_leader, spacing, leader_length, idm)[0]


@njit(cache=_CACHE)
def idm_rate(v, v_leader, a, a_leader, spacing, leader_length, idm):
    """Exact time derivative of eq. 5 (eq. 7-8 corrected):
    A[-delta (v/v0)^(delta-1) a/v0 - 2 (s*/g) (s*' + (s*/g) dv) / g], g' = -dv,
    s*' = s1 a / (2 sqrt(v v0)) + [dynamic > 0] (a T + (a dv + v (a - a_l)) / (2 sqrt(A b)));
    the s1 term's rate is taken as 0 at v = 0 (a standing vehicle)."""
    return _idm_rate_given(v, v_leader, a, a_leader, spacing, leader_length, idm, _idm_power(v, idm)[1])


@njit(cache=_CACHE)
def _idm_rate_given(v, v_leader, a, a_leader, spacing, leader_length, idm, power):
    """`idm_rate` from the response's (v/v0)^(delta-1) (`_idm_response_parts`)."""
    max_accel, desired_speed, time_headway, jam, s1, delta, root_ab = idm
    speed_ratio = max(v, 0.0) / desired_speed
    free = delta * power * a / desired_speed
    if not spacing < math.inf:  # no leader (isfinite, compiled, raises "invalid" on inf)
        return max_accel * (-free)
    approach_rate = v - v_leader
    s_star, dynamic = idm_desired_gap(v, v_leader, speed_ratio, time_headway, jam, s1, root_ab)
    gap = spacing - leader_length
    closing = approach_rate if gap != 0.0 else 0.0  # -g', 0 at contact (the gap held at the floor)
    gap = gap if gap != 0.0 else NET_GAP_FLOOR
    ratio = s_star / gap
    s1_rate = s1 * a / (2.0 * math.sqrt((v if v > 0.0 else 1.0) * desired_speed)) if v > 0.0 else 0.0
    dynamic_rate = a * time_headway + (a * approach_rate + v * (a - a_leader)) / root_ab if dynamic > 0.0 else 0.0
    return max_accel * (-free - 2.0 * ratio * (s1_rate + dynamic_rate + ratio * closing) / gap)


# ---------------------------------------------------------------- ACC: IDM + constant-acceleration heuristic


@njit(cache=_CACHE)
def cah_response(v, v_leader, a_leader, gap, max_accel):
    """Constant-acceleration heuristic (Kesting, Treiber & Helbing 2010, eq. 2.3): the
    acceleration that avoids a crash if the leader keeps its acceleration a~ = min(a_l, A):
    v^2 a~ / (v_l^2 - 2 s a~) where the leader would stop first (v_l (v - v_l) <= -2 s a~),
    else a~ - (v - v_l)^2 [v > v_l] / (2 s); s = net gap (floored at NET_GAP_FLOOR)."""
    s = max(gap, NET_GAP_FLOOR)
    a_eff = min(a_leader, max_accel)
    stop_first = v_leader * v_leader - 2.0 * s * a_eff  # > 0 when the first case is defined
    if v_leader * (v - v_leader) <= -2.0 * s * a_eff and stop_first > 0.0:
        return v * v * a_eff / stop_first
    closing = max(v - v_leader, 0.0)
    return a_eff - closing * closing / (2.0 * s)


@njit(cache=_CACHE)
def cah_rate(v, v_leader, a, a_leader_now, a_leader, gap, max_accel):
    """Time derivative of `cah_response` along the motion (v' = a, v_l' = a_leader_now,
    s' = v_l - v), the leader's acceleration a~ held constant: the heuristic's own assumption."""
    s = max(gap, NET_GAP_FLOOR)
    s_rate = (v_leader - v) if gap > NET_GAP_FLOOR else 0.0
    a_eff = min(a_leader, max_accel)
    stop_first = v_leader * v_leader - 2.0 * s * a_eff
    if v_leader * (v - v_leader) <= -2.0 * s * a_eff and stop_first > 0.0:
        stop_rate = 2.0 * v_leader * a_leader_now - 2.0 * s_rate * a_eff
        return (2.0 * v * a * a_eff * stop_first - v * v * a_eff * stop_rate) / (stop_first * stop_first)
    closing = v - v_leader
    if closing <= 0.0:
        return 0.0
    return -(closing * (a - a_leader_now) / s - closing * closing * s_rate / (2.0 * s * s))


@njit(cache=_CACHE)
def _acc_blend_parts(a_idm, a_cah, coolness, comfort_decel):
    """(`acc_blend`, tanh((a_IDM - a_CAH) / b)): the blend and the tanh its rate shares
    (0 where IDM alone applies)."""
    if a_idm >= a_cah:
        return a_idm, 0.0
    tanh_term = math.tanh((a_idm - a_cah) / comfort_decel)
    return (1.0 - coolness) * a_idm + coolness * (a_cah + comfort_decel * tanh_term), tanh_term


@njit(cache=_CACHE)
def acc_blend(a_idm, a_cah, coolness, comfort_decel):
    """Eq. 2.5 of Kesting et al. 2010: IDM where it brakes no harder than the CAH, else
    (1 - c) a_IDM + c [a_CAH + b tanh((a_IDM - a_CAH) / b)]."""
    return _acc_blend_parts(a_idm, a_cah, coolness, comfort_decel)[0]


@njit(cache=_CACHE)
def acc_blend_rate(a_idm, a_cah, rate_idm, rate_cah, coolness, comfort_decel):
    """Time derivative of `acc_blend` given the rates of its two inputs."""
    tanh_term = _acc_blend_parts(a_idm, a_cah, coolness, comfort_decel)[1]
    return _acc_blend_rate_given(a_idm, a_cah, rate_idm, rate_cah, coolness, tanh_term)


@njit(cache=_CACHE)
def _acc_blend_rate_given(a_idm, a_cah, rate_idm, rate_cah, coolness, tanh_term):
    """`acc_blend_rate` from the blend's tanh term (`_acc_blend_parts`)."""
    if a_idm >= a_cah:
        return rate_idm
    sech2 = 1.0 - tanh_term**2
    return (1.0 - coolness) * rate_idm + coolness * (rate_cah + sech2 * (rate_idm - rate_cah))


@njit(cache=_CACHE)
def _acc_response_parts(v, v_leader, a_leader, spacing, leader_length, idm, comfort_decel, coolness):
    """(`acc_response`, IDM's demand, the CAH's, IDM's (v/v0)^(delta-1), the blend's tanh):
    the demand and the parts its rate shares (the CAH's and the tanh 0 where they take no part)."""
    a_idm, power = _idm_response_parts(v, v_leader, spacing, leader_length, idm)
    if coolness <= 0.0 or not spacing < math.inf:  # no leader: nothing to anticipate
        return a_idm, a_idm, 0.0, power, 0.0
    a_cah = cah_response(v, v_leader, a_leader, spacing - leader_length, idm[0])
    demand, tanh_term = _acc_blend_parts(a_idm, a_cah, coolness, comfort_decel)
    return demand, a_idm, a_cah, power, tanh_term


@njit(cache=_CACHE)
def acc_response(v, v_leader, a_leader, spacing, leader_length, idm, comfort_decel, coolness):
    """An AV's demand: IDM (eq. 5), or with coolness c > 0 the ACC blend of IDM and the CAH;
    `a_leader` is the leader's latest acceleration (the CAH's input)."""
    return _acc_response_parts(v, v_leader, a_leader, spacing, leader_length, idm, comfort_decel, coolness)[0]


@njit(cache=_CACHE)
def acc_rate(v, v_leader, a, a_leader_now, a_leader, spacing, leader_length, idm, comfort_decel, coolness):
    """Time derivative of `acc_response` along the motion, given the vehicle's own applied
    acceleration `a` and its leader's `a_leader_now` (IDM: eq. 7-8 corrected)."""
    parts = _acc_response_parts(v, v_leader, a_leader, spacing, leader_length, idm, comfort_decel, coolness)
    return _acc_rate_given(
        v, v_leader, a, a_leader_now, a_leader, spacing, leader_length, idm, comfort_decel, coolness, parts[1:]
    )


@njit(cache=_CACHE)
def _acc_rate_given(
    v, v_leader, a, a_leader_now, a_leader, spacing, leader_length, idm, comfort_decel, coolness, parts
):  # fmt: skip
    """`acc_rate` from the response's parts (`_acc_response_parts` after the demand: IDM's and
    the CAH's demands, IDM's power, the blend's tanh), not computed again."""
    a_idm, a_cah, power, tanh_term = parts
    rate_idm = _idm_rate_given(v, v_leader, a, a_leader_now, spacing, leader_length, idm, power)
    if coolness <= 0.0 or not spacing < math.inf:
        return rate_idm
    gap = spacing - leader_length
    rate_cah = cah_rate(v, v_leader, a, a_leader_now, a_leader, gap, idm[0])
    return _acc_blend_rate_given(a_idm, a_cah, rate_idm, rate_cah, coolness, tanh_term)


# ---------------------------------------------------------------- arrays of any shape (numpy ufuncs)


def _ufunc(arguments: int):
    """numba's float64 ufunc of `arguments` inputs; numpy's (slow, same values) when numba's JIT is
    off (NUMBA_DISABLE_JIT, which `@vectorize` ignores: it cannot type the plain-Python callees)."""
    if config.DISABLE_JIT:
        return lambda function: np.vectorize(function, otypes=[np.float64])
    return vectorize([f"{_FLOAT}({', '.join([_FLOAT] * arguments)})"], cache=_CACHE)


@_ufunc(10)
def lcm_response_array(v, v_leader, spacing, leader_length, max_accel, desired_speed, decel, leader_decel, tau, jam):
    """`lcm_response` broadcast over arrays; the parameters as LcmParams orders them."""
    return lcm_response(v, v_leader, spacing, leader_length, (max_accel, desired_speed, decel, leader_decel, tau, jam))


@_ufunc(12)
def lcm_rate_array(
    v, v_leader, a, a_leader, spacing, leader_length, max_accel, desired_speed, decel, leader_decel, tau, jam
):
    """`lcm_rate` broadcast over arrays."""
    lcm = (max_accel, desired_speed, decel, leader_decel, tau, jam)
    return lcm_rate(v, v_leader, a, a_leader, spacing, leader_length, lcm)


@_ufunc(11)
def idm_response_array(
    v, v_leader, spacing, leader_length, max_accel, desired_speed, time_headway, jam, s1, delta, root_ab
):
    """`idm_response` broadcast over arrays; parameters (A, v0, T, s_jam, s1, delta, 2 sqrt(A b))."""
    idm = (max_accel, desired_speed, time_headway, jam, s1, delta, root_ab)
    return idm_response(v, v_leader, spacing, leader_length, idm)


@_ufunc(13)
def idm_rate_array(
    v, v_leader, a, a_leader, spacing, leader_length, max_accel, desired_speed, time_headway, jam, s1, delta, root_ab
):
    """`idm_rate` broadcast over arrays."""
    idm = (max_accel, desired_speed, time_headway, jam, s1, delta, root_ab)
    return idm_rate(v, v_leader, a, a_leader, spacing, leader_length, idm)


@_ufunc(14)
def acc_response_array(
    v, v_leader, a_leader, spacing, leader_length, max_accel, desired_speed, time_headway, jam, s1, delta, root_ab, b, c
):
    """`acc_response` broadcast over arrays; IDM's parameters, then b and the coolness c."""
    idm = (max_accel, desired_speed, time_headway, jam, s1, delta, root_ab)
    return acc_response(v, v_leader, a_leader, spacing, leader_length, idm, b, c)


@_ufunc(16)
def acc_rate_array(
    v,
    v_leader,
    a,
    a_leader_now,
    a_leader,
    spacing,
    leader_length,
    max_accel,
    desired_speed,
    time_headway,
    jam,
    s1,
    delta,
    root_ab,
    b,
    c,
):
    """`acc_rate` broadcast over arrays."""
    idm = (max_accel, desired_speed, time_headway, jam, s1, delta, root_ab)
    return acc_rate(v, v_leader, a, a_leader_now, a_leader, spacing, leader_length, idm, b, c)


# ---------------------------------------------------------------- one step of many platoons


@njit(cache=_CACHE, inline="always")
def delayed(buffer, ring_rows, newest, lag_frac, column):
    """The value at t - tau: linear between the two stored steps around it (see platoon.ReactionHistory);
    `ring_rows` (K, 2, M) holds, for each ring position of the newest entry, the buffer rows of
    those two steps per column. Plain scalar reads: a view of an array in this loop (a slice or
    a reshape) would cost a reference count each, about a quarter of a prediction's time."""
    newer = buffer[ring_rows[newest, 0, column], column]
    older = buffer[ring_rows[newest, 1, column], column]
    return newer + lag_frac[column] * (older - newer)


@njit(cache=_CACHE, inline="always")
def _lcm_of(p, i):
    """Vehicle i's LCM parameters from the table, in lcm_response's order."""
    return (
        p[P_MAX_ACCEL, i],
        p[P_DESIRED_SPEED, i],
        p[P_DECEL, i],
        p[P_LEADER_DECEL, i],
        p[P_REACTION_TIME, i],
        p[P_JAM_DISTANCE, i],
    )


@njit(cache=_CACHE, inline="always")
def _idm_of(p, i):
    """Vehicle i's IDM parameters from the table, in idm_response's order."""
    return (
        p[P_MAX_ACCEL, i],
        p[P_DESIRED_SPEED, i],
        p[P_TIME_HEADWAY, i],
        p[P_JAM_DISTANCE, i],
        p[P_S1, i],
        p[P_DELTA, i],
        p[P_ROOT_AB, i],
    )


@njit(cache=_CACHE, inline="always")
def _neighbour(x, v, leader, r, i):
    """(spacing, leader speed, leader index or -1) of vehicle i in row r; inf and its own speed without a leader."""
    j = leader[r, i]
    if j < 0:
        return math.inf, v[r, i], -1
    return x[r, j] - x[r, i], v[r, j], j


@njit(cache=_CACHE, inline="always")
def av_response(v, v_leader, a_leader, spacing, leader_length, p, i):
    """Vehicle i's AV demand from the table: IDM, or ACC with coolness > 0; with the parts
    its rate shares (`_acc_response_parts`)."""
    return _acc_response_parts(
        v, v_leader, a_leader, spacing, leader_length, _idm_of(p, i), p[P_COMFORT_DECEL, i], p[P_COOLNESS, i]
    )


@njit(cache=_CACHE, inline="always")
def av_rate(v, v_leader, a, a_leader_now, a_leader, spacing, leader_length, p, i, parts):
    """Time derivative of `av_response`, from its parts (all but the demand)."""
    idm = _idm_of(p, i)
    return _acc_rate_given(
        v, v_leader, a, a_leader_now, a_leader, spacing, leader_length, idm, p[P_COMFORT_DECEL, i], p[P_COOLNESS, i],
        parts,
    )  # fmt: skip


@njit(cache=_CACHE, inline="always")
def bounded(demand, p, i):
    """The applied acceleration: the demand clipped to [-emergency_decel, A]."""
    return min(max(demand, -p[P_EMERGENCY_DECEL, i]), p[P_MAX_ACCEL, i])


@njit(cache=_CACHE, inline="always")
def _step_row(
    r, x, v, a_now, leader, leader_length, model, p, external, response, response_rate, newest, ring_rows, lag_frac, dt,
    every_history, x_next, v_next, a, jerk, demand, parts,
):  # fmt: skip
    """Row r of `step_rows` (its arguments), into row r of x_next, v_next, a, jerk, demand;
    `newest` is the ring entry this step writes. `every_history` false: only HVs' LCM
    responses enter the history (a run in which no vehicle changes model reads no other).
    `parts` (rows, PART_SLOTS, n): scratch for what each response hands its rate (the LCM's
    s* and exp term; IDM's and the CAH's demands, IDM's power and the blend's tanh), so that
    the rate does not compute them again."""
    n = x.shape[1]
    for i in range(n):
        spacing, v_l, j = _neighbour(x, v, leader, r, i)
        if every_history or model[i] == HV:
            response[newest, r * n + i], parts[r, 0, i], parts[r, 1, i] = _lcm_response_parts(
                v[r, i], v_l, spacing, leader_length[r, i], _lcm_of(p, i)
            )
        if model[i] == AV:
            a_l = a_now[r, j] if j >= 0 else 0.0
            length = leader_length[r, i]
            av_parts = av_response(v[r, i], v_l, a_l, spacing, length, p, i)
            demand[r, i] = av_parts[0] + external[r, i]
            parts[r, 2, i], parts[r, 3, i], parts[r, 4, i], parts[r, 5, i] = av_parts[1:]
        elif model[i] != HV:
            demand[r, i] = external[r, i]
    for i in range(n):  # the delayed reads after this step's responses are in (tau < dt reads them)
        if model[i] == HV:
            demand[r, i] = delayed(response, ring_rows, newest, lag_frac, r * n + i) + external[r, i]
        a[r, i] = demand[r, i] if model[i] != HV and model[i] != AV else bounded(demand[r, i], p, i)
    for i in range(n):  # rates need every vehicle's acceleration at t, its leader's included
        spacing, v_l, j = _neighbour(x, v, leader, r, i)
        a_l = a[r, j] if j >= 0 else 0.0
        length = leader_length[r, i]
        if every_history or model[i] == HV:
            response_rate[newest, r * n + i] = _lcm_rate_given(
                v[r, i], v_l, a[r, i], a_l, spacing, _lcm_of(p, i), parts[r, 0, i], parts[r, 1, i]
            )
        if model[i] == AV:
            a_seen = a_now[r, j] if j >= 0 else 0.0
            av_parts = (parts[r, 2, i], parts[r, 3, i], parts[r, 4, i], parts[r, 5, i])
            jerk[r, i] = av_rate(v[r, i], v_l, a[r, i], a_l, a_seen, spacing, length, p, i, av_parts)
        elif model[i] != HV:
            jerk[r, i] = 0.0
    for i in range(n):
        if model[i] == HV:
            jerk[r, i] = delayed(response_rate, ring_rows, newest, lag_frac, r * n + i)
        if (model[i] == HV or model[i] == AV) and a[r, i] != demand[r, i]:
            jerk[r, i] = 0.0  # held at the bound
    half_dt2 = 0.5 * dt * dt
    for i in range(n):
        v_next[r, i] = v[r, i] + a[r, i] * dt
        x_next[r, i] = x[r, i] + v[r, i] * dt + half_dt2 * a[r, i]
        if v_next[r, i] < 0.0:
            x_next[r, i] = x[r, i] - v[r, i] * v[r, i] / (2.0 * a[r, i])
            v_next[r, i] = 0.0


@njit(cache=_CACHE)
def step_rows(
    x, v, a_now, leader, leader_length, model, p, external, response, response_rate, newest, ring_rows, lag_frac, dt
):
    """One ballistic step of M platoons of n vehicles; returns (x, v) at t + dt, (a, jerk,
    demand) at t and the new `newest`.

    x, v, a_now (M, n) the state (a_now: each vehicle's latest acceleration, the ACC's view of
    its leader); leader (M, n) leader index or -1; leader_length (M, n); model (n,);
    p (PARAMETER_ROWS, n); external (M, n); response, response_rate (D, M n) the HV history
    ring buffers and ring_rows (D, 2, M n), lag_frac (M n) their delayed-read indices
    (platoon.ReactionHistory).

    HV: the LCM response to the state at t - tau and that response's rate; AV: IDM or ACC
    now; both plus `external`, the driver's acceleration noise (0 without); EXTERNAL:
    `external` (its follower's jerk needs it), jerk 0. HV and AV demands are
    clipped to [-emergency_decel, A] (`bounded`), with jerk 0 while clipped; `demand` is the
    unclipped value. Every vehicle's LCM response and rate enter the history (a vehicle
    may change model: a joiner, AV_LC), so every reader finds its own. Integration:
    x += v dt + a dt^2/2, v += a dt; a vehicle that would reverse stops where v = 0, v^2/(2|a|) on.
    """
    rows, n = x.shape
    newest = (newest + 1) % response.shape[0]
    a, jerk, demand = np.empty((rows, n)), np.empty((rows, n)), np.empty((rows, n))
    x_next, v_next, parts = np.empty((rows, n)), np.empty((rows, n)), np.empty((rows, PART_SLOTS, n))
    for r in range(rows):
        _step_row(
            r, x, v, a_now, leader, leader_length, model, p, external, response, response_rate, newest, ring_rows,
            lag_frac, dt, True, x_next, v_next, a, jerk, demand, parts,
        )  # fmt: skip
    return x_next, v_next, a, jerk, demand, newest


@njit(cache=_CACHE, parallel=True)
def run_prescribed_leader(
    x,
    v,
    a_now,
    leader,
    leader_length,
    model,
    p,
    response,
    response_rate,
    newest,
    ring_rows,
    lag_frac,
    dt,
    lead_x,
    lead_v,
    lead_a,
    hold_last,
):
    """K steps of M platoons whose column 0 is prescribed: lead_x, lead_v, lead_a (M, K+1).

    Column 0 is EXTERNAL: its acceleration enters its follower's jerk; after every step
    its position, speed and acceleration are set from the prescription. Returns x, v
    (M, K+1, n) at t_0..t_K and a, jerk (M, K, n), the values at t_0..t_(K-1), as
    `step_rows` gives them; `hold_last`: (M, K+1, n), the last step's held at t_K (the
    planner's convention: nothing is applied from t_K within its horizon). The platoons are
    independent: they run in parallel threads (numba's prange), each the same arithmetic as
    alone, so the result does not depend on the number of threads; only HVs keep a history
    (no vehicle changes model here).
    """
    rows, n = x.shape
    steps = lead_x.shape[1] - 1
    depth = response.shape[0]
    xs = np.empty((rows, steps + 1, n))
    vs = np.empty((rows, steps + 1, n))
    held = steps + 1 if hold_last and steps > 0 else steps
    accels = np.empty((rows, held, n))
    jerks = np.empty((rows, held, n))
    x, v, a_now = x.copy(), v.copy(), a_now.copy()
    external = np.zeros((rows, n))
    x_next, v_next = np.empty((rows, n)), np.empty((rows, n))
    a, jerk, demand, parts = (
        np.empty((rows, n)),
        np.empty((rows, n)),
        np.empty((rows, n)),
        np.empty((rows, PART_SLOTS, n)),
    )
    for r in prange(rows):
        for i in range(n):  # element by element: a row view here would cost a reference count per step
            xs[r, 0, i], vs[r, 0, i] = x[r, i], v[r, i]
        for k in range(steps):
            external[r, 0] = lead_a[r, k]
            entry = (newest + k + 1) % depth
            _step_row(
                r, x, v, a_now, leader, leader_length, model, p, external, response, response_rate, entry, ring_rows,
                lag_frac, dt, False, x_next, v_next, a, jerk, demand, parts,
            )  # fmt: skip
            for i in range(n):
                x[r, i] = x_next[r, i]
                v[r, i] = v_next[r, i]
                a_now[r, i] = a[r, i]
            x[r, 0] = lead_x[r, k + 1]
            v[r, 0] = lead_v[r, k + 1]
            a_now[r, 0] = lead_a[r, k + 1]
            for i in range(n):
                xs[r, k + 1, i], vs[r, k + 1, i] = x[r, i], v[r, i]
                accels[r, k, i], jerks[r, k, i] = a[r, i], jerk[r, i]
        if held > steps:
            for i in range(n):
                accels[r, steps, i], jerks[r, steps, i] = accels[r, steps - 1, i], jerks[r, steps - 1, i]
    return xs, vs, accels, jerks, (newest + steps) % depth


def warm_up() -> None:
    """Compile (or load from the cache) the step and the prescribed-leader run for the array
    types every caller passes, so that a process's first real call is not its slowest: the
    planner calls this at start-up, before any request can come."""
    rows, n, depth = 1, 2, 3
    x, v = np.array([[20.0, 0.0]]), np.full((rows, n), 10.0)
    leader = np.array([[-1, 0]], dtype=np.int64)
    length = np.array([[0.0, 5.0]])
    model = np.array([EXTERNAL, HV], dtype=np.int64)
    p = np.ones((PARAMETER_ROWS, n))
    response, rate = np.zeros((depth, rows * n)), np.zeros((depth, rows * n))
    ring_rows = np.zeros((depth, 2, rows * n), dtype=np.int64)
    lag_frac = np.zeros(rows * n)
    a = np.zeros((rows, n))
    step_rows(x, v, a, leader, length, model, p, np.zeros((rows, n)), response, rate, 0, ring_rows, lag_frac, 0.1)
    lead = np.zeros((rows, 2))
    run_prescribed_leader(
        x, v, a, leader, length, model, p, response, rate, 0, ring_rows, lag_frac, 0.1, lead, lead, lead, False
    )
