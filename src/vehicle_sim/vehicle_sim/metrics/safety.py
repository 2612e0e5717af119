"""What a run did to the traffic: each follower's braking and jerk, braking events, collisions,
and the surrogate safety measures (TTC, DRAC, PET, net gap).

Computed from the recorded arrays alone (a RunLog, from an MCAP or an offline run), with the
driver classes' thresholds (`hard_braking_decel`, `emergency_decel`, vehicle_sim.metrics.braking).

Surrogate measures as SUMO's SSM device defines them (sumo.dlr.de/docs/Simulation/Output/SSM_Device):
for a follower and its leader, net gap g = x_leader - length_leader - x_follower and
closing speed dv = v_follower - v_leader; TTC = g / dv and DRAC = dv^2 / (2 g) while dv > 0;
PET of a merge: the time from the merging vehicle leaving a point of the lane until the
next vehicle reaches it. TTC, DRAC and the net gap take the lane-occupancy convention (SUMO's
SSM device and CommonRoad-CriMe read it so, the conservative one): a vehicle is in every lane
its body reaches into (`onboard_guard.band_range`, lanes `lane_width` wide centred on
y = k lane_width), so a car changing lanes counts against the vehicles ahead in both lanes
from the moment its body crosses the line until it has left the old lane wholly, and each
vehicle's leader is the nearest vehicle ahead sharing a lane with it. Collisions are bodies
that touch: their lateral extents overlap (|y_i - y_j| < (w_i + w_j) / 2) with no net gap.
"""

from __future__ import annotations

import numpy as np

from vehicle_sim.metrics.braking import EMERGENCY, HARD, events_from_arrays
from vehicle_sim.onboard_guard import band_range
from vehicle_sim.scenario import ROLE_AV, ROLE_AV_LC, ROLE_HV, ROLE_OBSTACLE, SCENARIO_SCHEMA, TARGET_LANE

DEFAULT_LANE_WIDTH = SCENARIO_SCHEMA["lane_change"]["lane_width"].default  # m

PAIR_CELLS = 2_000_000  # (step, vehicle, vehicle) cells `collision_pairs` holds at once: bounded memory


def collision_pairs(log) -> list[tuple[float, int, int]]:
    """(t, follower id, leader id) of every pair of bodies that touch (net gap <= 0 while their
    lateral extents overlap: the lane convention of the surrogate measures, so a car half across
    the line counts against both lanes), once per pair: the first contact ends the pair's counting
    (two bodies that pass through each other swap places, which is the same collision, not a
    second one). A standing vehicle counts as the one hit; two standing ones (a queue of collided
    cars) never. Ordered by time, then by the leader's position (frontmost first)."""
    vehicles = np.flatnonzero(np.isin(log.roles, (ROLE_HV, ROLE_AV, ROLE_AV_LC, ROLE_OBSTACLE)))
    if vehicles.size < 2:
        return []
    x, y = log.x_front[:, vehicles], log.y_front[:, vehicles]
    length, width, ids = log.length[vehicles], log.width[vehicles], log.ids[vehicles]
    standing = log.roles[vehicles] == ROLE_OBSTACLE
    present = np.isfinite(x) & np.isfinite(y)
    x0, y0 = np.where(present, x, 0.0), np.where(present, y, 0.0)
    order = np.arange(vehicles.size)
    beside = 0.5 * (width[:, None] + width[None, :])
    both_standing = standing[:, None] & standing[None, :]
    seen, pairs = set(), []
    rows = max(1, PAIR_CELLS // vehicles.size**2)  # steps per block: (steps, n, n) arrays of bounded size
    for first in range(0, len(log.t), rows):
        xb, yb, pb = x0[first : first + rows], y0[first : first + rows], present[first : first + rows]
        # j ahead of i: further on, or level with it and earlier in the log (each pair once)
        level = (xb[:, None, :] == xb[:, :, None]) & (order[None, :] < order[:, None])
        ahead = (xb[:, None, :] > xb[:, :, None]) | level
        touching = (
            ahead
            & pb[:, :, None]
            & pb[:, None, :]
            & (np.abs(yb[:, :, None] - yb[:, None, :]) < beside)
            & (xb[:, None, :] - length[None, None, :] - xb[:, :, None] <= 0)
            & ~both_standing[None]
        )
        for k, behind, leader in sorted(zip(*np.nonzero(touching), strict=True), key=lambda c: (c[0], -xb[c[0], c[2]])):
            pair = (int(ids[behind]), int(ids[leader]))
            if frozenset(pair) not in seen:
                seen.add(frozenset(pair))
                pairs.append((float(log.t[first + k]), *pair))
    return pairs


def lane_width_of(log) -> float:
    """The road's lane width, read off the log: the lateral position of the vehicles recorded on
    the target lane (lane_y: its centre is one lane width from the origin lane's); the default
    scenario's where that says nothing (nobody there, or a log whose lanes are all at y = 0)."""
    target = (log.lanes == TARGET_LANE) & (log.roles != ROLE_AV_LC)[None, :] & np.isfinite(log.y_front)
    width = float(np.median(log.y_front[target])) if target.any() else 0.0
    return width if width > 0 else DEFAULT_LANE_WIDTH


def surrogate_measures(log, t_from: float, av_lc_id: int = 0, pairs=None, lane_width: float | None = None) -> dict:
    """Min TTC (s, with its pair and time), max DRAC (m/s^2), min net gap (m) over every
    follower-leader pair from t_from, lanes by occupancy (module docstring; `lane_width` default:
    `lane_width_of(log)`); PET (s) of AV_LC's cut-in. None where undefined (nobody closing in;
    no cut-in; the follower never reached the point)."""
    rows = np.flatnonzero(log.t >= t_from - 1e-9)
    t, x, v, y = log.t[rows], log.x_front[rows], log.v[rows], log.y_front[rows]
    present = np.isfinite(x) & np.isfinite(y)
    follows = np.isin(log.roles, (ROLE_HV, ROLE_AV, ROLE_AV_LC))  # the stopped vehicles only lead
    x0 = np.where(present, x, 0.0)
    low, high = band_range(np.where(present, y, 0.0), log.width[None, :], lane_width or lane_width_of(log))
    ahead = (x0[:, None, :] > x0[:, :, None]) & present[:, :, None] & present[:, None, :] & follows[None, :, None]
    contacts = collision_pairs(log) if pairs is None else pairs
    ttc, drac, gap, leader = [], [], [], []  # per lane band: each follower's nearest vehicle ahead in it
    for lane in range(int(np.min(low[present], initial=0)), int(np.max(high[present], initial=0)) + 1):
        inside = (low <= lane) & (lane <= high)
        gaps = np.where(ahead & inside[:, :, None] & inside[:, None, :],
                        x0[:, None, :] - log.length[None, None, :] - x0[:, :, None], np.inf)  # fmt: skip
        nearest = np.argmin(gaps, axis=2)  # (k, i)
        g = np.take_along_axis(gaps, nearest[..., None], axis=2)[..., 0]
        speed = np.nan_to_num(v)
        closing = np.where(np.isfinite(g), speed - np.take_along_axis(speed, nearest, axis=1), 0.0)
        danger = np.isfinite(g) & (closing > 0) & (g > 0)
        for t_contact, behind, front in contacts:  # contact ends a pair's counting
            for i, j in ((log.column(behind), log.column(front)), (log.column(front), log.column(behind))):
                danger[:, i] &= ~((nearest[:, i] == j) & (t >= t_contact - 1e-9))
        ttc.append(np.where(danger, g / np.where(danger, closing, 1.0), np.inf))
        drac.append(np.where(danger, closing**2 / (2 * np.where(danger, g, 1.0)), 0.0))
        gap.append(g)
        leader.append(nearest)
    ttc, drac, gap, leader = (np.stack(q) for q in (ttc, drac, gap, leader))  # (lanes, k, i)
    out = {"min_ttc_s": None, "min_ttc_pair": None, "min_ttc_t": None, "max_drac_m_s2": float(drac.max(initial=0.0))}
    if np.isfinite(ttc).any():
        lane, k, i = np.unravel_index(np.argmin(ttc), ttc.shape)
        out.update(
            min_ttc_s=float(ttc[lane, k, i]),
            min_ttc_pair=[int(log.ids[i]), int(log.ids[leader[lane, k, i]])],
            min_ttc_t=float(t[k]),
        )
    paired = np.isfinite(gap)
    out["min_net_gap_m"] = float(gap[paired].min()) if paired.any() else None
    out["pet_s"] = cut_in_pet(log, t, x, y, present, av_lc_id)
    return out


def cut_in_pet(log, t, x, y, present, av_lc_id: int) -> float | None:
    """PET of the cut-in: from the first step AV_LC overlaps the target lane laterally (its
    rear then at x_r) until the target-lane vehicle behind it reaches x_r."""
    if av_lc_id not in log.ids:
        return None
    i = log.column(av_lc_id)
    target = [
        j for j in range(len(log.ids)) if log.roles[j] in (ROLE_HV, ROLE_AV) and np.any(log.lanes[:, j] == TARGET_LANE)
    ]
    if not target:
        return None
    lane_y = float(np.nanmedian(y[:, target]))
    width = float(np.median(log.width[target]))
    inside = present[:, i] & (np.abs(y[:, i] - lane_y) < 0.5 * (log.width[i] + width))
    if not inside.any():
        return None
    k = int(np.argmax(inside))
    rear = x[k, i] - log.length[i]
    behind = [j for j in target if present[k, j] and x[k, j] < rear]
    if not behind:
        return None
    follower = max(behind, key=lambda j: x[k, j])
    reached = np.flatnonzero(present[k:, follower] & (x[k:, follower] >= rear))
    return float(t[k + reached[0]] - t[k]) if reached.size else None


def vehicle_thresholds(log, drivers: dict) -> tuple[np.ndarray, np.ndarray]:
    """(hard_braking_decel, emergency_decel) per vehicle: the recorded true drivers' where the
    log has them (lc_msgs/DriverTable), else the driver class's."""
    hard, emergency = class_thresholds(log.roles, drivers)
    for j, vehicle_id in enumerate(log.ids):
        own = (getattr(log, "drivers", None) or {}).get(int(vehicle_id))
        if own is not None:
            hard[j], emergency[j] = own["hard_braking_decel"], own["emergency_decel"]
    return hard, emergency


def class_thresholds(roles, drivers: dict) -> tuple[np.ndarray, np.ndarray]:
    """(hard_braking_decel, emergency_decel) per vehicle from its role's driver class."""
    kinds = ["hv" if role == ROLE_HV else "av" for role in roles]
    return (
        np.array([drivers[kind]["hard_braking_decel"] for kind in kinds]),
        np.array([drivers[kind]["emergency_decel"] for kind in kinds]),
    )


def run_safety(log, drivers: dict, t_from: float, av_lc_id: int = 0) -> dict:
    """Per target-lane follower of AV_LC (behind it at t_from): min acceleration and max |jerk|
    from t_from on; counts of hard- and emergency-braking events and of collisions; the events."""
    rows = log.t >= t_from - 1e-9
    t, accel, jerk = log.t[rows], log.a[rows], log.jerk[rows]
    modelled = np.isin(log.roles, (ROLE_HV, ROLE_AV))
    hard, emergency = vehicle_thresholds(log, drivers)
    events = events_from_arrays(t, accel, log.ids, modelled, hard, emergency)
    first = int(np.flatnonzero(rows)[0])
    i = log.column(av_lc_id)
    followers = [
        j
        for j in range(len(log.ids))
        if modelled[j] and log.lanes[first, j] == TARGET_LANE and log.x_front[first, j] < log.x_front[first, i]
    ]
    followers.sort(key=lambda j: -log.x_front[first, j])
    per_follower = {
        int(log.ids[j]): {
            "min_accel_m_s2": float(np.nanmin(accel[:, j])),
            "max_abs_jerk_m_s3": float(np.nanmax(np.abs(jerk[:, j]))),
        }
        for j in followers
    }
    pairs = collision_pairs(log)
    collisions = [pair for pair in pairs if pair[0] >= t_from - 1e-9]
    return {
        **surrogate_measures(log, t_from, av_lc_id, pairs),
        "followers": per_follower,
        "min_follower_accel_m_s2": min((f["min_accel_m_s2"] for f in per_follower.values()), default=float("nan")),
        "min_accel_any_vehicle_m_s2": float(np.nanmin(accel[:, modelled | (log.roles == ROLE_AV_LC)])),
        "hard_braking_events": sum(e.kind == HARD for e in events),
        "emergency_braking_events": sum(e.kind == EMERGENCY for e in events),
        "collisions": len(collisions),
        "events": [e.describe() for e in events]
        + [f"collision at t = {c[0]:.1f} s: vehicle {c[1]} into {c[2]}" for c in collisions],
        "marks": [[e.kind, e.vehicle_id, e.t_start] for e in events] + [["collision", c[1], c[0]] for c in collisions],
    }


def safety_line(safety: dict) -> str:
    """One line for a summary: the worst follower braking, the event counts, the SSM figures."""
    return (
        f"min follower acceleration {safety['min_follower_accel_m_s2']:.2f} m/s^2, "
        f"hard braking {safety['hard_braking_events']}, emergency braking {safety['emergency_braking_events']}, "
        f"collisions {safety['collisions']}; min TTC, max DRAC, min net gap, PET: {ssm_text(safety)}"
    )


def ssm_text(safety: dict) -> str:
    """'2.55 s [0 -> 1000], 4.65 m/s^2, 11.88 m, 0.60 s' ('-' where undefined)."""

    def number(value, unit: str) -> str:
        return "-" if value is None else f"{value:.2f} {unit}"

    pair = safety["min_ttc_pair"]
    ttc = number(safety["min_ttc_s"], "s") + (f" [{pair[0]} -> {pair[1]}]" if pair else "")
    return ", ".join(
        [
            ttc,
            number(safety["max_drac_m_s2"], "m/s^2"),
            number(safety["min_net_gap_m"], "m"),
            number(safety["pet_s"], "s"),
        ]
    )


def guard_summary(log) -> str:
    """One line: how often the onboard safety layer overrode the plan, first when, toward whom, hardest."""
    if not log.guard:
        return "never acted"
    first = log.guard[0]
    return (
        f"overrode {len(log.guard)} commands, first at t = {first.t:.1f} s toward vehicle "
        f"{first.ahead_id} ({first.gap:.1f} m ahead), hardest {min(e.applied for e in log.guard):.2f} m/s^2"
    )
