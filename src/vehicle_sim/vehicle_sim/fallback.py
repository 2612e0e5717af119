"""The car's own driving when its tracker goes silent mid-lane-change: it finishes or aborts the
lane change on its own and never brakes beyond the onboard safety layer.

The lockstep hands AV_LC to it once no command has come within the watchdog
(vehicle_sim.lockstep). Which lane, decided once when it takes over, on the car's own check:
the target lane (the lane change completed) when its centre is already over the line or the
target lane is clear by the onboard layer's own rule (`target_lane_clear`: Gipps' safe speed
of the car behind the target lane's leader, and of the target lane's follower behind the car,
at least their speeds now); else its own lane (the lane change aborted). Lateral: toward that
lane's centre at a lateral speed of (y_ref - y) / `lateral_time`, at most `max_lateral_speed`,
reached through the heading within `heading_time`; the steering that turns the kinematic
bicycle at that rate (phi' = v tan(delta) / l, paper eq. 12), at most `max_steer`.
Longitudinal: its speed held (a command of 0) and bounded by the onboard safety layer
(vehicle_sim.onboard_guard) toward every vehicle ahead in a lane its body occupies: Gipps' car
following, braking at most at the emergency deceleration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle_sim.onboard_guard import MIN_SPEED, GuardSettings, band_range, guard_command, safe_speed


@dataclass(frozen=True)
class FallbackSettings:
    """vehicle_sim_node.yaml's fallback_* keys: the car's own lateral law and safety layer."""

    lateral_time: float  # s to close the lateral offset at the capped lateral speed's slope
    max_lateral_speed: float  # m/s
    heading_time: float  # s to reach the heading that lateral speed needs
    max_steer: float  # rad
    guard: GuardSettings  # the onboard safety layer's b, b_l, s0, emergency bound and step

    @classmethod
    def of(cls, parameters: dict, dt: float) -> FallbackSettings:
        """From the node's parameters (vehicle_sim_node.yaml's fallback_* keys); `dt`: its control step."""
        p = parameters
        guard = GuardSettings(True, p["fallback_decel"], p["fallback_leader_decel"], p["fallback_standstill_gap"],
                              p["fallback_emergency_decel"], dt)  # fmt: skip
        return cls(p["fallback_lateral_time"], p["fallback_max_lateral_speed"], p["fallback_heading_time"],
                   p["fallback_max_steer"], guard)  # fmt: skip


def fallback_lane(y: float, lane_width: float, clear: bool) -> float:
    """The centre the car goes to: the target lane's (y = lane_width) once its centre is over the
    line or that lane is `clear`, else its own (y = 0)."""
    return lane_width if y > 0.5 * lane_width or clear else 0.0


def target_lane_clear(ego: int, traffic, lane_width: float, guard: GuardSettings) -> bool:
    """Whether the car may enter the target lane (centred at y = lane_width) now: toward the
    nearest vehicle ahead in it and for the nearest one behind it toward the car, Gipps' safe
    speed (vehicle_sim.onboard_guard.safe_speed, the layer's b, b_l, s0 and step) is at least
    the speed each drives at now. `traffic`: lc_msgs Vehicles, every vehicle as the state shows it."""
    x_front, v, length = np.asarray(traffic.x_front, float), np.asarray(traffic.v, float), np.asarray(traffic.length)
    low, high = band_range(np.asarray(traffic.y, float), np.asarray(traffic.width, float), lane_width)
    in_target = (low <= 1) & (high >= 1)
    in_target[ego] = False
    ahead = np.flatnonzero(in_target & (x_front > x_front[ego]))
    behind = np.flatnonzero(in_target & (x_front <= x_front[ego]))
    pairs = []  # (rear, front) pairs that must keep their speed
    if ahead.size:
        pairs.append((ego, int(ahead[np.argmin(x_front[ahead])])))
    if behind.size:
        pairs.append((int(behind[np.argmax(x_front[behind])]), ego))
    for rear, front in pairs:
        gap = x_front[front] - length[front] - x_front[rear]
        if (
            safe_speed(gap, v[rear], v[front], guard.leader_decel, guard.decel, guard.step, guard.standstill_gap)
            < v[rear]
        ):
            return False
    return True


def fallback_steering(y: float, heading: float, v: float, y_ref: float, wheelbase: float, s: FallbackSettings) -> float:
    """The steering angle (rad) that brings the car toward the lane centre `y_ref` (module docstring)."""
    lateral = min(max((y_ref - y) / s.lateral_time, -s.max_lateral_speed), s.max_lateral_speed)
    speed = max(v, MIN_SPEED)
    wanted = math.asin(min(max(lateral / speed, -1.0), 1.0))
    yaw_rate = (wanted - heading) / s.heading_time
    return min(max(math.atan(yaw_rate * wheelbase / speed), -s.max_steer), s.max_steer)


def fallback_command(ego: int, traffic, y_ref: float, lane_width: float, wheelbase: float, s: FallbackSettings):
    """(acceleration, steering) for vehicle `ego` of `traffic` (lc_ros.messages.Vehicles: every
    vehicle as the state shows it) going to the lane centred at `y_ref`."""
    steer = fallback_steering(
        float(traffic.y_front[ego]), float(traffic.heading[ego]), float(traffic.v[ego]), y_ref, wheelbase, s
    )
    action = guard_command(
        0.0, ego, traffic.x_front, traffic.y, traffic.heading, traffic.v, traffic.a, traffic.length,
        traffic.width, lane_width, s.guard,
    )  # fmt: skip
    return action.accel, steer
