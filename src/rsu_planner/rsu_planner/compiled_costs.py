"""Compiled kernels of a candidate batch's evaluation: AV_LC's sampled motion (paper eq. 9-11)
and, per candidate, the costs J_LC and J_TF (eq. 18-20) with the bounds on speed,
acceleration and jerk (eq. 21-23) and on the followers' gaps and braking.

One pass per candidate (numba's prange: threads change nothing but the time) instead of a
dozen (N, K+1, m) temporaries. The arithmetic is the vectorised evaluation's, operation for
operation, and so are its sums (`pairwise_sum`: numpy's order along a contiguous row; the
followers' step sums in numpy's order along that axis), so a batch's objectives and
constraints are what the numpy code they replace gave, bit for bit; the scalar reference
(`rsu_planner.scalar_reference`) is the plain check of every formula. The helpers that take
arrays are inlined (`inline="always"`, as in vehicle_sim.kernels): called, each would pass its
arrays with reference counts per sample, five sixths of the motion's assembly.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from vehicle_sim.numba_threads import use_fork_safe_threads

from rsu_planner.ellipse import broadcast_at

use_fork_safe_threads()

PAIRWISE_BLOCK = 128  # numpy's PW_BLOCKSIZE: runs up to this long are summed in 8 lanes
LANES = 8  # numpy's unrolling of a pairwise block


def contiguous(*arrays) -> tuple[np.ndarray, ...]:
    """Each operand as a writable C-contiguous array (copied only where it is not one): one
    array type per operand, so one compiled signature per kernel (a strided or read-only
    operand, a one-row batch's column or a replan's track, would make numba compile another,
    seconds, in the middle of a run)."""
    return tuple(np.require(q, requirements=("C", "W")) for q in arrays)


@njit(cache=True, inline="always")
def _block_sum(values, start: int, count: int) -> float:
    """numpy's sum of at most PAIRWISE_BLOCK values: below 8 in turn, else in 8 lanes combined
    as ((0+1)+(2+3))+((4+5)+(6+7)), the remainder after them in turn."""
    if count < LANES:
        total = 0.0
        for i in range(count):
            total += values[start + i]
        return total
    lanes = np.empty(LANES)
    for j in range(LANES):
        lanes[j] = values[start + j]
    i = LANES
    while i < count - count % LANES:
        for j in range(LANES):
            lanes[j] += values[start + i + j]
        i += LANES
    total = ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) + ((lanes[4] + lanes[5]) + (lanes[6] + lanes[7]))
    while i < count:
        total += values[start + i]
        i += 1
    return total


@njit(cache=True, inline="always")
def pairwise_sum(values, start: int, count: int) -> float:
    """Sum of values[start : start + count] in numpy's pairwise order (`@TYPE@_pairwise_sum`):
    blocks of up to 128 as `_block_sum`, longer runs as the sum of their two halves (the first
    a multiple of 8 long), each so. The recursion runs on an explicit stack: numba's cache
    cannot hold a recursive function (loaded back, it crashes)."""
    if count <= PAIRWISE_BLOCK:
        return _block_sum(values, start, count)
    depth = 2 * (int(math.log2(count)) + 2)
    seg_start, seg_count = np.empty(depth, np.int64), np.empty(depth, np.int64)
    phase, partial = np.zeros(depth, np.int64), np.empty(depth)
    seg_start[0], seg_count[0], top, done = start, count, 0, 0
    while top >= 0:
        s, c = seg_start[top], seg_count[top]
        if c <= PAIRWISE_BLOCK:
            partial[done] = _block_sum(values, s, c)
            done += 1
            top -= 1
            continue
        half = c // 2
        half -= half % LANES
        if phase[top] < 2:  # the first half, then the second
            phase[top] += 1
            top += 1
            seg_start[top] = s if phase[top - 1] == 1 else s + half
            seg_count[top] = half if phase[top - 1] == 1 else c - half
            phase[top] = 0
        else:  # both halves summed: their sum replaces them
            partial[done - 2] = partial[done - 2] + partial[done - 1]
            done -= 1
            top -= 1
    return partial[0]


@njit(cache=True)
def safety_term(v, v_leader, net_gap, v_small, approaching: bool, ttc: bool) -> float:
    """Eq. 18 at one step: lambda (dv)^2 + 1 / (s^2 + v_small), dv = v_leader - v, s the net gap;
    lambda = 1 while closing in (`approaching`) or where dv >= 0 (the paper's printed sign);
    `ttc`: lambda |dv| / s instead (docs/REPRODUCTION.md)."""
    dv = v_leader - v
    active = dv < 0.0 if approaching else dv >= 0.0
    gap = net_gap if math.isfinite(net_gap) else math.inf
    if ttc:
        return (abs(dv) if active else 0.0) / max(gap, math.sqrt(v_small))
    return (dv * dv if active else 0.0) + 1.0 / (gap * gap + v_small)


@njit(cache=True, inline="always")
def step_cost(comfort, efficiency, safety, weights) -> float:
    """Eq. 19-20's summand: each term weighted and normalised, weights = (w_comfort, n_comfort,
    w_efficiency, n_efficiency, w_safety, n_safety), summed left to right."""
    return (weights[0] * comfort / weights[1] + weights[2] * efficiency / weights[3]) + weights[4] * safety / weights[5]


@njit(cache=True, inline="always")
def _polynomial(shifted, powers, i, r, p, d) -> float:
    """Derivative d of polynomial p of row r at tau: sum_j shifted[r, p, d, j] tau^j with
    tau^j = powers[i, j], summed in two lanes (even and odd j) as numpy's einsum sums a
    length-6 contraction."""
    even = (shifted[r, p, d, 0] * powers[i, 0] + shifted[r, p, d, 2] * powers[i, 2]) + (
        shifted[r, p, d, 4] * powers[i, 4]
    )
    odd = (shifted[r, p, d, 1] * powers[i, 1] + shifted[r, p, d, 3] * powers[i, 3]) + (
        shifted[r, p, d, 5] * powers[i, 5]
    )
    return even + odd


@njit(cache=True, inline="always")
def _quintic_at(shifted, step_powers, end_powers, i, r, p, d, at_end) -> float:
    """Derivative d of polynomial p of row r at tau = i dt, or at the row's end (tau = T) where
    `at_end`: the powers of the one or the other table."""
    if at_end:
        return _polynomial(shifted, end_powers, r, r, p, d)
    return _polynomial(shifted, step_powers, i, r, p, d)


@njit(cache=True, inline="always")
def _quintic_state(shifted, step_powers, end_powers, i, r, p, at_end):
    """Position, speed, acceleration and jerk of polynomial p of row r (`_quintic_at`)."""
    return (_quintic_at(shifted, step_powers, end_powers, i, r, p, 0, at_end),
            _quintic_at(shifted, step_powers, end_powers, i, r, p, 1, at_end),
            _quintic_at(shifted, step_powers, end_powers, i, r, p, 2, at_end),
            _quintic_at(shifted, step_powers, end_powers, i, r, p, 3, at_end))  # fmt: skip


@njit(cache=True, parallel=True)
def assemble_motion(
    shifted, step_powers, end_powers, duration, k_start, k_end, v_end, dt, s1_x, s1_v, s1_a, s1_jerk, y0, end_y
):  # fmt: skip
    """AV_LC's (N, K+1) x, y, vx, vy, ax, ay, jx, jy: stage 1 before k_start, the quintics
    (shifted (N, 2, 4, 6): x's and y's coefficients of derivatives 0-3) up to k_end, lane
    keeping at v_end on end_y after it. The quintics' tau = min((k - k_start) dt, T) takes
    only the values i dt and each row's T: step_powers (K+1, 6) holds (i dt)^0..(i dt)^5,
    end_powers (N, 6) T^0..T^5 (numpy's powers, formed once)."""
    rows, samples = shifted.shape[0], step_powers.shape[0]
    out = np.empty((8, rows, samples))
    x, y, vx, vy, ax, ay, jx, jy = out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7]
    for row in prange(rows):
        r = np.int64(row)
        for k in range(samples):
            if k < k_start[r]:
                x[r, k], vx[r, k], ax[r, k], jx[r, k] = s1_x[k], s1_v[k], s1_a[k], s1_jerk[k]
                y[r, k], vy[r, k], ay[r, k], jy[r, k] = y0, 0.0, 0.0, 0.0
                continue
            i = k - k_start[r]
            at_end = i * dt > duration[r]  # tau clipped to T
            after_time = max((k - k_end[r]) * dt, 0.0)
            if after_time > 0:
                x[r, k] = _quintic_at(shifted, step_powers, end_powers, i, r, 0, 0, at_end) + v_end[r] * after_time
                vx[r, k], ax[r, k], jx[r, k] = v_end[r], 0.0, 0.0
                y[r, k], vy[r, k], ay[r, k], jy[r, k] = end_y, 0.0, 0.0, 0.0
                continue
            px0, vx[r, k], ax[r, k], jx[r, k] = _quintic_state(shifted, step_powers, end_powers, i, r, 0, at_end)
            x[r, k] = px0 + 0.0
            y[r, k], vy[r, k], ay[r, k], jy[r, k] = _quintic_state(shifted, step_powers, end_powers, i, r, 1, at_end)
    return x, y, vx, vy, ax, ay, jx, jy


# costs_and_bounds' bound columns by name: each is the constraint of evaluation.CONSTRAINTS so named
SPEED_MIN, SPEED_MAX, ACCELERATION, JERK, FOLLOWER_COLLISION, FOLLOWER_DECEL = range(6)
BOUND_COLUMNS = 6


@njit(cache=True, parallel=True)
def costs_and_bounds(
    x, vx, vy, ax, ay, jx, jy, k_start, k_end, k_own_leader, target_x, target_v, target_length,
    stage1_leader_x, stage1_leader_v, stage1_leader_length, fx, fv, fa, fjerk, lead_x, lead_v,
    lengths, desired, follower_weights, decel_limit, av_desired, weights, v_small, approaching, ttc,
    plan_end, dt, limits,
):  # fmt: skip
    """Per candidate: objectives (N, 2) J_LC, J_TF and bounds (N, 6): the worst of v_min - speed,
    speed - v_max, |a| - a_max, |j| - j_max over stage 2 (limits = (v_min, v_max, a_max, j_max)),
    the followers' worst overlap with the vehicle ahead and their hardest braking beyond
    decel_limit.

    AV_LC (rows of x .. jy) behind its stage-1 leader, and behind the target-lane leader
    (target_x, target_v, target_length: (1 or N, K+1)) from k_own_leader; the m followers (fx, fv,
    fa, fjerk: (N, K+1, m)) each behind the one ahead, the first behind lead_x, lead_v (N, K+1);
    lengths (m + 1,) the lengths of the vehicle ahead of each (the virtual leader's first).
    `plan_end`: only the steps up to t_end count.
    """
    rows, samples = x.shape
    m = fx.shape[2]
    objectives = np.empty((rows, 2))
    bounds = np.empty((rows, BOUND_COLUMNS))
    for row in prange(rows):
        r = np.int64(row)
        per_step = np.empty(samples)
        worst = np.full(4, -math.inf)
        for k in range(samples):
            stage2 = k_start[r] <= k <= k_end[r]
            speed = math.hypot(vx[r, k], vy[r, k])
            jerk = math.hypot(jx[r, k], jy[r, k])
            if k >= k_own_leader[r]:
                leader_x, leader_v = broadcast_at(target_x, r, k), broadcast_at(target_v, r, k)
                leader_length = broadcast_at(target_length, r, k)
            else:
                leader_x, leader_v, leader_length = stage1_leader_x[k], stage1_leader_v[k], stage1_leader_length
            safety = safety_term(vx[r, k], leader_v, leader_x - leader_length - x[r, k], v_small, approaching, ttc)
            cost = step_cost(jerk if stage2 else abs(jx[r, k]), abs(speed - av_desired), safety, weights)
            per_step[k] = cost * (1.0 if k <= k_end[r] else 0.0) if plan_end else cost
            if stage2:
                worst[SPEED_MIN] = max(worst[SPEED_MIN], limits[0] - speed)
                worst[SPEED_MAX] = max(worst[SPEED_MAX], speed - limits[1])
                worst[ACCELERATION] = max(worst[ACCELERATION], math.hypot(ax[r, k], ay[r, k]) - limits[2])
                worst[JERK] = max(worst[JERK], jerk - limits[3])
        objectives[r, 0] = pairwise_sum(per_step, 0, samples) * dt
        follower_sums = np.zeros(m)
        follower_steps = np.empty(samples)  # one follower's, summed pairwise when it is the only one
        overlap, braking = -math.inf, -math.inf
        for i in range(m):
            hardest = -math.inf
            for k in range(samples):
                ahead_x = lead_x[r, k] if i == 0 else fx[r, k, i - 1]
                ahead_v = lead_v[r, k] if i == 0 else fv[r, k, i - 1]
                spacing = ahead_x - fx[r, k, i]
                safety = safety_term(fv[r, k, i], ahead_v, spacing - lengths[i], v_small, approaching, ttc)
                cost = step_cost(abs(fjerk[r, k, i]), abs(fv[r, k, i] - desired[i]), safety, weights)
                if plan_end:
                    cost = cost * (1.0 if k <= k_end[r] else 0.0)
                follower_steps[k] = cost
                follower_sums[i] += cost  # numpy sums a (N, K+1, m > 1) array along K in turn
                overlap = max(overlap, lengths[i] - spacing)
                hardest = max(hardest, -fa[r, k, i])
            if m == 1:  # ... and a (N, K+1, 1) one as a contiguous row
                follower_sums[i] = pairwise_sum(follower_steps, 0, samples)
            braking = max(braking, hardest - decel_limit[i])
        objectives[r, 1] = pairwise_sum(follower_sums * follower_weights, 0, m) * dt
        for column in (SPEED_MIN, SPEED_MAX, ACCELERATION, JERK):
            bounds[r, column] = worst[column]
        bounds[r, FOLLOWER_COLLISION], bounds[r, FOLLOWER_DECEL] = overlap, braking
    return objectives, bounds
