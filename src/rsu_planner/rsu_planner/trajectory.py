"""AV_LC's motion for a batch of candidate decisions, in closed form (paper eq. 9-11).

Stage 1 (t0 .. t_start): the shared IDM prediction. Stage 2 (t_start .. t_end): quintic
x(tau), y(tau), tau = t - t_start, continuous in position, speed and acceleration with
stage 1 and ending with acceleration 0 (eq. 10, with x''(t_start) = a_start). After t_end:
lane keeping on the target lane centre at v_end (what the tracker's reference does).
A replan from mid-manoeuvre (wait 0) starts both quintics from AV_LC's current state: the
lateral one from (y, y', y'') of `PlanningState.lateral` to `PlanningState.end_y`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsu_planner.compiled_costs import assemble_motion, contiguous
from rsu_planner.quintic import derivative_coefficients, powers_of, quintic_coefficients
from rsu_planner.state import PlanningState


def natural_distance(v_start, a_start, v_end, duration):
    """x_end - x_start at which the quintic's t^5 term vanishes: T (v0 + v1)/2 + T^2 a0 / 12 (a_end = 0)."""
    return duration * (v_start + v_end) / 2.0 + duration**2 * a_start / 12.0


@dataclass
class Motion:
    """Arrays (N, K+1) at t0 + k dt; k_start, k_end (N,); coefficients (N, 6) in tau = t - t_start."""

    x: np.ndarray  # front bumper (m)
    y: np.ndarray  # lateral, 0 = origin lane centre (m)
    vx: np.ndarray
    vy: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    jx: np.ndarray
    jy: np.ndarray
    k_start: np.ndarray
    k_end: np.ndarray
    x_coeffs: np.ndarray
    y_coeffs: np.ndarray
    x_start: np.ndarray
    distance: np.ndarray  # x_end - x_start (m)

    @property
    def heading(self) -> np.ndarray:
        return np.arctan2(self.vy, self.vx)


def lane_change_start(state: PlanningState, decisions: np.ndarray):
    """k_start and AV_LC's (x, v, a) there from stage 1, and the distance x_end - x_start, per
    row of decisions (N, 4): where each lane change starts and how far it goes."""
    wait, duration, v_end, offset = decisions.T
    k_start = np.rint(wait / state.dt).astype(np.int64)
    s1 = state.stage1
    x_start, v_start, a_start = s1.x[k_start], s1.v[k_start], s1.a[k_start]
    return k_start, x_start, v_start, a_start, natural_distance(v_start, a_start, v_end, duration) + offset


def lane_change_motion(state: PlanningState, decisions: np.ndarray) -> Motion:
    """AV_LC's motion for decisions (N, 4) = [wait, duration, v_end, distance_offset] (s, s, m/s, m)."""
    decisions = np.atleast_2d(np.asarray(decisions, float))
    _, duration, v_end, _ = decisions.T
    dt = state.dt
    k_start, x_start, v_start, a_start, distance = lane_change_start(state, decisions)
    k_end = k_start + np.rint(duration / dt).astype(np.int64)
    s1 = state.stage1
    x_coeffs = quintic_coefficients(x_start, v_start, a_start, x_start + distance, v_end, 0.0, duration)
    y0, vy0, ay0 = state.lateral
    y_coeffs = quintic_coefficients(y0, vy0, ay0, state.end_y, 0.0, 0.0, duration)
    # stage 1 before k_start, the quintics (position .. jerk) to k_end, lane keeping at v_end
    # after; the quintics' tau = min((k - k_start) dt, T) is some i dt or T: their powers once
    x, y, vx, vy, ax, ay, jx, jy = assemble_motion(
        derivative_coefficients(np.stack([x_coeffs, y_coeffs], axis=1)), powers_of(np.arange(state.steps + 1) * dt),
        powers_of(duration), *contiguous(duration, k_start, k_end, v_end), dt, *contiguous(s1.x, s1.v, s1.a, s1.jerk),
        float(y0), float(state.end_y),
    )  # fmt: skip
    return Motion(x, y, vx, vy, ax, ay, jx, jy, k_start, k_end, x_coeffs, y_coeffs, x_start, distance)
