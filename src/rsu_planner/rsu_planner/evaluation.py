"""Objectives (J_LC, J_TF) and constraints G <= 0 for a batch of candidates (paper eq. 16-26).

Everything is vectorised over the candidates: AV_LC's motion in closed form
(`trajectory`), and the m followers simulated as one (N, 1 + m) platoon with the
simulator's own step function. Column 0 of that platoon is a virtual leader for the
first follower: the vehicle ahead of the gap until the insertion time, AV_LC from then
on, so the topology is the same for every candidate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from vehicle_sim.platoon import PlatoonState

from rsu_planner.compiled_costs import (
    ACCELERATION,
    FOLLOWER_COLLISION,
    FOLLOWER_DECEL,
    JERK,
    SPEED_MAX,
    SPEED_MIN,
    contiguous,
    costs_and_bounds,
    safety_term,
)
from rsu_planner.ellipse import FAR, closest_approach, semi_axes
from rsu_planner.state import PlanningState
from rsu_planner.trajectory import Motion, lane_change_motion

CONSTRAINTS = (
    ("speed_min", "AV_LC's speed falls below v_min during the lane change"),
    ("speed_max", "AV_LC's speed exceeds v_max during the lane change"),
    ("acceleration", "AV_LC's acceleration exceeds a_max"),
    ("jerk", "AV_LC's jerk exceeds j_max"),
    ("distance_min", "the longitudinal distance of the lane change is below distance_min"),
    ("distance_max", "the longitudinal distance of the lane change is above distance_max"),
    ("collision_leader", "too close to vehicle {leader} (target-lane leader)"),
    ("collision_follower", "too close to vehicle {follower} (target-lane follower)"),
    ("collision_obstacle", "too close to the stopped vehicles in AV_LC's lane"),
    ("follower_collision", "a target-lane follower would collide"),
    ("follower_decel", "a target-lane follower would brake harder than follower_decel_max and than it would anyway"),
    ("collision_committed", "too close to vehicle {committed} on its predicted path (a committed plan, or its lane)"),
)
CONSTRAINT_NAMES = tuple(name for name, _ in CONSTRAINTS)


@dataclass
class FollowerPrediction:
    """Arrays (N, K+1, m) of the followers, and the virtual leader's (N, K+1) and insertion step (N,)."""

    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    jerk: np.ndarray
    leader_x: np.ndarray
    leader_v: np.ndarray
    k_insert: np.ndarray


@dataclass
class Evaluation:
    objectives: np.ndarray  # (N, 2): J_LC, J_TF
    constraints: np.ndarray  # (N, len(CONSTRAINTS)), feasible when all <= 0
    motion: Motion
    followers: FollowerPrediction


def insertion_steps(state: PlanningState, motion: Motion) -> np.ndarray:
    """Step from which the first follower follows AV_LC, per candidate (K+1: never)."""
    return steps_by_rule(state.insertion_rule, state.insertion_offset, state.steps, motion)


def own_leader_steps(state: PlanningState, motion: Motion) -> np.ndarray:
    """Step from which AV_LC's cost takes the gap's leader as its own, per candidate (K+1: never)."""
    return steps_by_rule(state.own_leader_rule, state.own_leader_offset, state.steps, motion)


def steps_by_rule(rule: str, offset: float, steps: int, motion: Motion) -> np.ndarray:
    """The first step of the insertion `rule` (t0, t_start, lateral_overlap at |y| >= offset)."""
    if rule == "t0":
        return np.zeros_like(motion.k_start)
    if rule == "t_start":
        return motion.k_start.copy()
    over = np.abs(motion.y) >= offset
    return np.where(over.any(axis=1), over.argmax(axis=1), steps + 1)


def predict_followers(state: PlanningState, motion: Motion) -> FollowerPrediction:
    """Simulate the followers behind the virtual leader for every candidate at once."""
    n, steps = motion.x.shape[0], state.steps
    k_insert = insertion_steps(state, motion)
    inserted = np.arange(steps + 1)[None, :] >= k_insert[:, None]
    lead = state.leader
    if any(c.joins_gap for c in state.committed):
        vl_x, vl_v, vl_a = _rearmost_in_gap(state, motion, inserted)
    else:
        vl_x = np.where(inserted, motion.x, lead.x[None, :])
        vl_v = np.where(inserted, motion.vx, lead.v[None, :])
        vl_a = np.where(inserted, motion.ax, lead.a[None, :])
    f0 = state.followers
    batch = PlatoonState(f0.t, *np.repeat(np.stack([f0.x, f0.v, f0.a, f0.jerk])[:, None, :], n, axis=1))
    # before t0 follower 1 followed the vehicle ahead of the gap: its reaction history holds
    # that, also for a candidate that cuts in at t0 (a human cannot answer the cut-in earlier);
    # every candidate shares that past
    batch.x[:, 0], batch.v[:, 0], batch.a[:, 0] = vl_x[:, 0], vl_v[:, 0], vl_a[:, 0]
    # the simulator's step, compiled, for every candidate and step at once (column 0 prescribed)
    # (at t_K the last step's a and jerk: nothing is applied from it within the horizon)
    x, v, a, jerk = state.follower_runs(n)(batch, vl_x, vl_v, vl_a, hold_last=True)
    return FollowerPrediction(x[:, :, 1:], v[:, :, 1:], a[:, :, 1:], jerk[:, :, 1:], vl_x, vl_v, k_insert)


def _gap_vehicles(state: PlanningState) -> tuple[np.ndarray, ...]:
    """(C, K+1) x, v, a, length and (C, K+1) in-lane mask of the vehicles a lane change into the
    gap may meet in it: the gap's leader (row 0) and every commitment that joins the gap."""
    joining = [c for c in state.committed if c.joins_gap]
    k = np.arange(state.steps + 1)
    lead = state.leader
    x = np.stack([lead.x, *(c.x for c in joining)])
    v = np.stack([lead.v, *(c.v for c in joining)])
    a = np.stack([lead.a, *(c.a for c in joining)])
    length = np.array([state.leader_length, *(c.length for c in joining)])
    present = np.stack([np.ones_like(k, bool), *(k >= c.k_insert for c in joining)])
    return x, v, a, length, present


def _rearmost_in_gap(state: PlanningState, motion: Motion, inserted: np.ndarray):
    """The first follower's leader, (N, K+1) x, v, a: the rearmost vehicle in the gap, of the
    gap's leader, the commitments that have joined it and (once inserted) AV_LC."""
    x, v, a, _, present = _gap_vehicles(state)
    cand_x = np.concatenate([np.where(present, x, np.inf)[None].repeat(motion.x.shape[0], 0),
                             np.where(inserted, motion.x, np.inf)[:, None]], axis=1)  # fmt: skip
    cand_v = np.concatenate([np.broadcast_to(v, cand_x[:, :-1].shape), motion.vx[:, None]], axis=1)
    cand_a = np.concatenate([np.broadcast_to(a, cand_x[:, :-1].shape), motion.ax[:, None]], axis=1)
    pick = cand_x.argmin(axis=1)[:, None]
    return tuple(np.take_along_axis(q, pick, axis=1)[:, 0] for q in (cand_x, cand_v, cand_a))


def _leader_after_insertion(state: PlanningState, motion: Motion):
    """AV_LC's leader in the target lane (N, K+1) x, v, length: the nearest vehicle in the gap
    ahead of it (the gap's leader when none is)."""
    x, v, _, length, present = _gap_vehicles(state)
    ahead = present[None] & (x[None] > motion.x[:, None])
    ahead[:, 0] |= ~ahead.any(axis=1)
    pick = np.where(ahead, x[None], np.inf).argmin(axis=1)[:, None]
    x_b, v_b = (np.broadcast_to(q[None], ahead.shape) for q in (x, v))
    l_b = np.broadcast_to(length[None, :, None], ahead.shape)
    return tuple(np.take_along_axis(q, pick, axis=1)[:, 0] for q in (x_b, v_b, l_b))


_safety_terms = np.vectorize(safety_term, otypes=[float])


def safety_cost(v, v_leader, net_gap, costs: dict):
    """Eq. 18 at every step (`compiled_costs.safety_term`, elementwise): lambda (dv)^2 +
    1 / (s^2 + v_small), dv = v_leader - v, s = net gap (m).

    lambda = 1 while the vehicle closes in on its leader (dv < 0) under the default
    `approaching` convention; `paper` applies eq. 18's printed condition dv >= 0.
    `safety_form: ttc` replaces the term by lambda |dv| / s (1/s, the unit of N_safety), an
    alternative reading examined in docs/REPRODUCTION.md; the default is eq. 18 as printed.
    """
    return _safety_terms(
        v, v_leader, net_gap, costs["v_small"], costs["safety_sign"] == "approaching", costs["safety_form"] == "ttc"
    )


def cost_weights(costs: dict) -> np.ndarray:
    """(w_comfort, n_comfort, w_efficiency, n_efficiency, w_safety, n_safety): `step_cost`'s weights."""
    names = ("w_comfort", "n_comfort", "w_efficiency", "n_efficiency", "w_safety", "n_safety")
    return np.array([costs[name] for name in names], float)


def weighted_terms(comfort, efficiency, safety, costs: dict) -> np.ndarray:
    """Stack the three per-step terms, each normalised and weighted (eq. 19-20)."""
    return np.stack(
        [
            costs["w_comfort"] * comfort / costs["n_comfort"],
            costs["w_efficiency"] * efficiency / costs["n_efficiency"],
            costs["w_safety"] * safety / costs["n_safety"],
        ],
        axis=-1,
    )


def evaluate(state: PlanningState, decisions: np.ndarray, settings: dict) -> Evaluation:
    """Objectives and constraints of decisions (N, 4) = [wait, duration, v_end, distance_offset]."""
    return evaluate_motion(state, lane_change_motion(state, decisions), settings)


def predicted_braking(state, decisions) -> dict[int, float]:
    """Each follower's hardest acceleration (m/s^2) over the horizon as the RSU predicts it for the
    plan `decisions` (its own models: set beside the realised one: `replay --check`, the demo, the work zone)."""
    followers = predict_followers(state, lane_change_motion(state, np.asarray(decisions, float)[None, :]))
    minimum = followers.a[0].min(axis=0)
    return {int(vehicle): float(a) for vehicle, a in zip(state.follower_ids, minimum, strict=True)}


def evaluate_motion(state: PlanningState, motion: Motion, settings: dict) -> Evaluation:
    """Objectives and constraints of AV_LC's sampled motions (a lane change's, or an abort's)."""
    followers = predict_followers(state, motion)
    costs, c = settings["costs"], settings["constraints"]
    if any(commitment.joins_gap for commitment in state.committed):
        target_x, target_v, target_len = _leader_after_insertion(state, motion)
    else:
        target_x, target_v = state.leader.x[None, :], state.leader.v[None, :]
        target_len = np.array([[state.leader_length]], float)
    # eq. 19-20 sum over the 0.1 s steps; we sum times dt (a time integral, in seconds), so
    # that J does not depend on the step: the paper's plain sum is 1/dt = 10 times ours
    objectives, bounds = costs_and_bounds(
        *contiguous(motion.x, motion.vx, motion.vy, motion.ax, motion.ay, motion.jx, motion.jy),
        *contiguous(motion.k_start, motion.k_end),
        own_leader_steps(state, motion), target_x, target_v, target_len, state.stage1_leader_x, state.stage1_leader_v,
        float(state.stage1_leader_length), followers.x, followers.v, followers.a, followers.jerk,
        followers.leader_x, followers.leader_v, state.follower_params.length,
        state.follower_params.desired_speed[1:], state.follower_weights,
        # each follower's braking against the limit or the braking it would apply anyway
        # (traffic the plan does not cause)
        np.maximum(c["follower_decel_max"], state.follower_decel_undisturbed), float(state.av_lc_desired_speed),
        cost_weights(costs), float(costs["v_small"]), costs["safety_sign"] == "approaching",
        costs["safety_form"] == "ttc", settings["cost_horizon"] == "plan_end", float(state.dt),
        np.array([c["v_min"], c["v_max"], c["a_max"], c["j_max"]], float),
    )  # fmt: skip
    return Evaluation(objectives, _constraints(state, motion, followers, bounds, settings), motion, followers)


def _constraints(state, motion, followers, bounds, settings) -> np.ndarray:
    """Every column of G: `bounds` (the compiled speed, acceleration, jerk and follower bounds),
    the distance bounds and the ellipse clearances (eq. 24-26)."""
    c = settings["constraints"]
    a_lc, b_lc = semi_axes(state.av_lc_length, state.av_lc_width, c["ellipse_scale"])
    heading = motion.heading
    cx = motion.x - 0.5 * state.av_lc_length * np.cos(heading)
    cy = motion.y - 0.5 * state.av_lc_length * np.sin(heading)

    def clearance(x_front, y, length, width, h_other=0.0):
        """The margin less the least distance to T tracks over the horizon: x_front, y and
        heading (T, 1 or N, K+1), length and width (T, 1, 1), or each broadcasting to those
        (T = 1: the shape of one track). One branch and bound over all their samples side
        by side: the least over all is the least of each one's least."""
        a_o, b_o = semi_axes(length, width, c["ellipse_scale"])
        # the other's ellipse centre, half a length behind its front bumper along its heading
        h_o = np.asarray(h_other, float)
        others = (x_front - 0.5 * length * np.cos(h_o), y - 0.5 * length * np.sin(h_o), h_o, a_o, b_o)
        stacked = [np.shape(q) for q in others if np.ndim(q) == 3]
        if stacked:  # (T, R, K+1) -> (R, T (K+1)): the tracks side by side
            tracks, rows = max(q[0] for q in stacked), max(q[1] for q in stacked)
            if tracks == 0:
                return np.full(motion.x.shape[0], -np.inf)
            shape = (tracks, rows, heading.shape[1])
            # (a fresh C array each, for any T: the kernel is compiled for one array type)
            others = [np.array(np.broadcast_to(q, shape).transpose(1, 0, 2).reshape(rows, -1)) for q in others]
        closest = closest_approach(
            cx,
            cy,
            heading,
            a_lc,
            b_lc,
            *others,
            points=c["ellipse_points"],
            far=c["safety_margin"] + FAR,  # beyond it the constraint holds by more than FAR
        )
        return c["safety_margin"] - closest

    d0 = state.lane_width
    g_leader = clearance(state.leader.x[None, :], d0, state.leader_length, state.leader_width)
    g_follower = clearance(followers.x[:, :, 0], d0, state.follower_params.length[1], state.follower_params.width[1])
    obstacle_x, obstacle_length, obstacle_width = (
        np.asarray(q, float)[:, None, None] for q in (state.obstacle_x, state.obstacle_length, state.obstacle_width)
    )
    g_obstacle = clearance(obstacle_x, 0.0, obstacle_length, obstacle_width)
    if state.committed:
        x, y, heading_c, length, width = state.committed_stacked
        g_committed = clearance(x, y, length, width, heading_c)
    else:
        g_committed = np.full(motion.x.shape[0], -np.inf)
    columns = {
        "speed_min": bounds[:, SPEED_MIN],
        "speed_max": bounds[:, SPEED_MAX],
        "acceleration": bounds[:, ACCELERATION],
        "jerk": bounds[:, JERK],
        "distance_min": c["distance_min"] - motion.distance,
        "distance_max": motion.distance - c["distance_max"],
        "collision_leader": g_leader,
        "collision_follower": g_follower,
        "collision_obstacle": g_obstacle,
        "follower_collision": bounds[:, FOLLOWER_COLLISION],
        "follower_decel": bounds[:, FOLLOWER_DECEL],
        "collision_committed": g_committed,
    }
    return np.stack([columns[name] for name in CONSTRAINT_NAMES], axis=1)
