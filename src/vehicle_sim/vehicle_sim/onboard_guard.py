"""The onboard longitudinal safety layer: no plan drives the car into a vehicle ahead of it.

The car's, whoever drives it: the tracker bounds every command with it (mpc_tracker.service),
the plan-once work-zone arms' path follower too, and the car's own fallback when the tracker
goes silent (vehicle_sim.fallback).

Whatever the tracker commands is bounded, every control step, by a safe speed toward every
vehicle ahead in every lane the car's body occupies when it reaches that vehicle. Lanes are
bands `lane_width` wide centred on y = k lane_width (the road frame of lc_msgs/VehicleState);
a body occupies every band its lateral extent reaches into (the lane-occupancy convention: a
car changing lanes is in both lanes from the moment its body crosses the line). A vehicle is
ahead when its front bumper is; the car reaches it in gap / v, moving sideways meanwhile at
the lateral speed it has now (v sin(heading), measured, not planned): so a car that drives
straight watches the lanes its body is in, one that steers out of a lane does not brake for
a standing car it passes beside, and one that steers into a lane watches it before its body
gets there; a car that stops steering is back to the lanes it is in within one step. The
safe speed is Gipps' (1981, eq. 6):

    v_safe = -b tau + sqrt(b^2 tau^2 + b (2 (g - s0) - v tau + v_l^2 / b_l))

the highest speed at the end of this control step (tau) from which the car, braking at b,
stops s0 short of where the vehicle ahead (net gap g, speed v_l) stops if it brakes from now
at b_l: the harder of `leader_decel` and the deceleration it is seen to brake at. The command
is bounded by (v_safe - v) / tau, the acceleration that reaches v_safe within the step, and
the result by the car's emergency deceleration: the layer acts within one control step, and a
standing car behind a standing one holds (v_safe = 0 at the standstill gap).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

GUARD_NONE, GUARD_SAFE_SPEED, GUARD_EMERGENCY = 0, 1, 2  # lc_msgs/ControlCommand.GUARD_*
NO_VEHICLE = -1


@dataclass(frozen=True)
class GuardSettings:
    """mpc.yaml's `guard`: b, b_l, s0 of Gipps' safe speed, the emergency bound, the control step."""

    enabled: bool
    decel: float  # b (m/s^2): the braking the safe speed leaves room for
    leader_decel: float  # b_l (m/s^2): the least braking assumed of a vehicle ahead
    standstill_gap: float  # s0 (m): net gap kept to a standing vehicle ahead
    emergency_decel: float  # m/s^2: the hardest it brakes
    step: float  # tau (s): the control step

    @classmethod
    def of(cls, mpc_settings: dict) -> GuardSettings:
        g = mpc_settings["guard"]
        return cls(
            g["enabled"], g["decel"], g["leader_decel"], g["standstill_gap"], g["emergency_decel"],
            mpc_settings["sample_time"],
        )  # fmt: skip


@dataclass(frozen=True)
class GuardAction:
    """One step's command after the layer: what it bounded, toward whom, and why."""

    accel: float  # m/s^2, the command to apply
    planned: float  # m/s^2, the tracker's command before the layer
    kind: int  # GUARD_NONE, GUARD_SAFE_SPEED or GUARD_EMERGENCY
    vehicle: int  # index of the vehicle ahead that bounds it (NO_VEHICLE: none ahead)
    gap: float  # m, net gap to it (inf: none ahead)

    @property
    def acted(self) -> bool:
        return self.kind != GUARD_NONE


def safe_speed(gap, v, v_leader, leader_decel, decel: float, step: float, standstill_gap: float):
    """Gipps' safe speed (module docstring) for arrays of vehicles ahead; 0 where none is left."""
    root = decel * decel * step * step + decel * (
        2.0 * (gap - standstill_gap) - v * step + v_leader * v_leader / leader_decel
    )
    return np.maximum(-decel * step + np.sqrt(np.maximum(root, 0.0)), 0.0)


def band_range(y, width, lane_width: float) -> tuple[np.ndarray, np.ndarray]:
    """The first and last lane band (k: centre k lane_width) a body at y of `width` reaches into."""
    low = np.floor((y - 0.5 * width) / lane_width - 0.5) + 1
    high = np.ceil((y + 0.5 * width) / lane_width + 0.5) - 1
    return low, high


def vehicles_ahead(ego: int, x_front, y, heading, v, length, width, lane_width: float) -> np.ndarray:
    """Indices of the vehicles whose front is ahead of `ego`'s and whose body shares a lane band
    with `ego`'s as it will be when it reaches them (module docstring)."""
    y, width = np.asarray(y, float), np.asarray(width, float)
    gaps = x_front - length - x_front[ego]
    reach = np.maximum(gaps, 0.0) / max(v[ego], MIN_SPEED)
    y_ego = y[ego] + v[ego] * np.sin(heading[ego]) * reach
    low, high = band_range(y, width, lane_width)
    own_low, own_high = band_range(y_ego, width[ego], lane_width)
    ahead = (np.maximum(low, own_low) <= np.minimum(high, own_high)) & (x_front > x_front[ego])
    ahead[ego] = False
    return np.flatnonzero(ahead)


MIN_SPEED = 0.1  # m/s: below it the time to reach a vehicle ahead counts as at this speed


def guard_command(
    accel: float, ego: int, x_front, y, heading, v, a, length, width, lane_width: float, s: GuardSettings
):
    """The command `accel` for vehicle `ego` bounded by the safe speed toward every vehicle ahead
    in a lane its body occupies as it reaches it (arrays over every vehicle: front bumper x,
    centre y, heading, speed, acceleration, length, width), then at the emergency deceleration."""
    if not s.enabled:
        return GuardAction(accel, accel, GUARD_NONE, NO_VEHICLE, np.inf)
    x_front, v, a, length = (np.asarray(q, float) for q in (x_front, v, a, length))
    ahead = vehicles_ahead(ego, x_front, y, heading, v, length, width, lane_width)
    if ahead.size == 0:
        return GuardAction(accel, accel, GUARD_NONE, NO_VEHICLE, np.inf)
    gaps = x_front[ahead] - length[ahead] - x_front[ego]
    braking = np.maximum(s.leader_decel, -a[ahead])
    v_safe = safe_speed(gaps, v[ego], v[ahead], braking, s.decel, s.step, s.standstill_gap)
    nearest = int(np.argmin(v_safe))
    bound = (float(v_safe[nearest]) - float(v[ego])) / s.step
    vehicle, gap = int(ahead[nearest]), float(gaps[nearest])
    if accel <= bound:
        return GuardAction(accel, accel, GUARD_NONE, vehicle, gap)
    if bound < -s.emergency_decel:
        return GuardAction(-s.emergency_decel, accel, GUARD_EMERGENCY, vehicle, gap)
    return GuardAction(bound, accel, GUARD_SAFE_SPEED, vehicle, gap)


def guard_command_scalar(accel, ego, x_front, y, heading, v, a, length, width, lane_width, s):
    """Plain reference of `guard_command`: one vehicle at a time, the same rules (tested equal)."""
    if not s.enabled:
        return GuardAction(accel, accel, GUARD_NONE, NO_VEHICLE, math.inf)

    def bands(centre, body):
        low = math.floor((centre - body / 2) / lane_width - 0.5) + 1
        high = math.ceil((centre + body / 2) / lane_width + 0.5) - 1
        return low, high

    best = None  # (v_safe, index, gap)
    for j in range(len(x_front)):
        if j == ego or x_front[j] <= x_front[ego]:
            continue
        gap = x_front[j] - length[j] - x_front[ego]
        reach = max(gap, 0.0) / max(v[ego], MIN_SPEED)
        own_low, own_high = bands(y[ego] + v[ego] * math.sin(heading[ego]) * reach, width[ego])
        low, high = bands(y[j], width[j])
        if max(low, own_low) > min(high, own_high):
            continue
        b, tau = s.decel, s.step
        root = b * b * tau * tau + b * (
            2 * (gap - s.standstill_gap) - v[ego] * tau + v[j] ** 2 / max(s.leader_decel, -a[j])
        )
        speed = max(-b * tau + math.sqrt(max(root, 0.0)), 0.0)
        if best is None or speed < best[0]:
            best = (speed, j, gap)
    if best is None:
        return GuardAction(accel, accel, GUARD_NONE, NO_VEHICLE, math.inf)
    bound = (best[0] - v[ego]) / s.step
    if accel <= bound:
        return GuardAction(accel, accel, GUARD_NONE, best[1], best[2])
    if bound < -s.emergency_decel:
        return GuardAction(-s.emergency_decel, accel, GUARD_EMERGENCY, best[1], best[2])
    return GuardAction(bound, accel, GUARD_SAFE_SPEED, best[1], best[2])
