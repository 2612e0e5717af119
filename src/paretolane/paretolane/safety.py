"""What a run did to the traffic: each follower's braking and jerk, braking events, collisions.

Computed from the recorded arrays alone (a RunLog, from an MCAP or an offline run), with the
driver classes' thresholds (`hard_braking_decel`, `emergency_decel`, vehicle_sim.braking).
"""

from __future__ import annotations

import itertools

import numpy as np
from vehicle_sim.braking import EMERGENCY, HARD, events_from_arrays
from vehicle_sim.scenario import ROLE_AV, ROLE_AV_LC, ROLE_HV, TARGET_LANE


def collision_pairs(log) -> list[tuple[float, int, int]]:
    """(t, follower id, leader id) of every pair in one lane whose net gap is <= 0, first time each."""
    movers = [j for j in range(len(log.ids)) if log.roles[j] in (ROLE_HV, ROLE_AV, ROLE_AV_LC)]
    seen, pairs = set(), []
    for k in range(len(log.t)):
        present = [j for j in movers if np.isfinite(log.x_front[k, j])]
        for lane in set(log.lanes[k, present].tolist()):
            members = sorted((j for j in present if log.lanes[k, j] == lane), key=lambda j: -log.x_front[k, j])
            for ahead, behind in itertools.pairwise(members):
                gap = log.x_front[k, ahead] - log.length[ahead] - log.x_front[k, behind]
                pair = (int(log.ids[behind]), int(log.ids[ahead]))
                if gap <= 0 and pair not in seen:
                    seen.add(pair)
                    pairs.append((float(log.t[k]), *pair))
    return pairs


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
    hard, emergency = class_thresholds(log.roles, drivers)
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
    collisions = [pair for pair in collision_pairs(log) if pair[0] >= t_from - 1e-9]
    return {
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
    """One line for a summary: the worst follower braking and the event counts."""
    return (
        f"min follower acceleration {safety['min_follower_accel_m_s2']:.2f} m/s^2, "
        f"hard braking {safety['hard_braking_events']}, emergency braking {safety['emergency_braking_events']}, "
        f"collisions {safety['collisions']}"
    )
