"""MOBIL, "Minimizing Overall Braking Induced by Lane changes" (Kesting, Treiber & Helbing 2007,
"General lane-changing model MOBIL for car-following models", TRR 1999, eq. 1-3): when a
vehicle c changes lanes, decided from car-following accelerations alone.

Safety (eq. 1): the new follower n must not brake harder than b_safe behind c,
ã_n >= -b_safe. Incentive (eq. 2, the symmetric rule):
ã_c - a_c + p [(ã_n - a_n) + (ã_o - a_o)] > Δa_th, with a the accelerations now, ã after the
change, o the old follower and p the politeness. The accelerations are each vehicle's own
model (vehicle_sim.car_following: LCM for HVs, IDM or ACC for AVs) at the parameters it is
given: a car running MOBIL knows the nominal classes, not the drivers. The LCM's response is
taken without its reaction delay (the criterion compares situations, it does not drive).
A standing vehicle's spacing below its leader's length (an overlap) is unsafe outright.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vehicle_sim.car_following import acc_acceleration, idm_acceleration, lcm_acceleration
from vehicle_sim.parameters import AV, HV, DriverParams


@dataclass(frozen=True)
class MobilSettings:
    politeness: float  # p: weight of the others' acceleration change (0 egoistic .. 1 altruistic)
    safe_decel: float  # b_safe: the new follower's hardest acceptable braking (m/s^2, > 0)
    threshold: float  # Δa_th: the least advantage worth a lane change (m/s^2)

    @classmethod
    def of(cls, settings: dict) -> MobilSettings:
        return cls(float(settings["politeness"]), float(settings["safe_decel"]), float(settings["threshold"]))


@dataclass(frozen=True)
class MobilVerdict:
    change: bool
    reason: str  # "change", "unsafe" (eq. 1 fails) or "no incentive" (eq. 2 fails)
    incentive: float  # the left side of eq. 2 minus Δa_th (m/s^2)
    new_follower_accel: float  # ã_n (m/s^2); 0 with no new follower
    new_leader: int  # index of the vehicle c would follow (-1: none)
    new_follower: int  # index of the vehicle that would follow c (-1: none)


def model_acceleration(params: DriverParams, j: int, v, v_leader, a_leader, spacing, leader_length) -> float:
    """Vehicle j's acceleration behind a leader at `spacing` (front to front; inf: none) from its
    own model; an externally driven vehicle (an obstacle) keeps 0."""
    p = params.subset([j])
    args = (np.array([v], float), np.array([v_leader], float))
    spacing, leader_length = np.array([spacing], float), np.array([leader_length], float)
    if params.model[j] == HV:
        return float(lcm_acceleration(*args, spacing, leader_length, p.lcm)[0])
    if params.model[j] == AV:
        if p.coolness[0] > 0:
            return float(
                acc_acceleration(*args, np.array([a_leader], float), spacing, leader_length, p.idm, p.coolness)[0]
            )
        return float(idm_acceleration(*args, spacing, leader_length, p.idm)[0])
    return 0.0


def neighbours(x: np.ndarray, lanes: np.ndarray, lane: int, i: int) -> tuple[int, int]:
    """(leader, follower) of a vehicle at x[i] in `lane`, by front bumper; -1 where there is none."""
    others = np.flatnonzero((lanes == lane) & (np.arange(len(x)) != i))
    ahead, behind = others[x[others] >= x[i]], others[x[others] < x[i]]
    leader = int(ahead[np.argmin(x[ahead])]) if ahead.size else -1
    follower = int(behind[np.argmax(x[behind])]) if behind.size else -1
    return leader, follower


def mobil_verdict(
    i: int, x: np.ndarray, v: np.ndarray, a: np.ndarray, lanes: np.ndarray, target_lane: int,
    params: DriverParams, settings: MobilSettings,
) -> MobilVerdict:  # fmt: skip
    """Whether vehicle i changes from its lane (lanes[i]) to `target_lane` now (eq. 1-2)."""
    length = params.length

    def accel(j: int, leader: int) -> float:
        if j < 0:
            return 0.0
        if leader < 0:
            return model_acceleration(params, j, v[j], v[j], 0.0, np.inf, 0.0)
        return model_acceleration(params, j, v[j], v[leader], a[leader], x[leader] - x[j], length[leader])

    old_leader, old_follower = neighbours(x, lanes, lanes[i], i)
    new_leader, new_follower = neighbours(x, lanes, target_lane, i)
    overlap = (new_leader >= 0 and x[new_leader] - length[new_leader] <= x[i]) or (
        new_follower >= 0 and x[i] - length[i] <= x[new_follower]
    )
    a_n_after = accel(new_follower, i) if new_follower >= 0 else 0.0
    a_c_now, a_c_after = accel(i, old_leader), accel(i, new_leader)
    a_n_now = accel(new_follower, new_leader)
    a_o_now, a_o_after = accel(old_follower, i), accel(old_follower, old_leader)
    gain = a_c_after - a_c_now + settings.politeness * ((a_n_after - a_n_now) + (a_o_after - a_o_now))
    incentive = gain - settings.threshold
    if overlap or a_n_after < -settings.safe_decel:
        return MobilVerdict(False, "unsafe", incentive, a_n_after, new_leader, new_follower)
    if incentive <= 0:
        return MobilVerdict(False, "no incentive", incentive, a_n_after, new_leader, new_follower)
    return MobilVerdict(True, "change", incentive, a_n_after, new_leader, new_follower)
