"""The car's own driving when its tracker goes silent mid-lane-change: it finishes or aborts the
lane change on its own and never brakes beyond the onboard safety layer.

The lockstep hands AV_LC to it once no command has come within the watchdog
(vehicle_sim.lockstep). Which lane: the one its centre is in (over the line, the target lane:
the lane change is completed; not yet, its own lane: it is aborted), the conservative choice
that never crosses the line again. Lateral: toward that lane's centre at a lateral speed of
(y_ref - y) / `lateral_time`, at most `max_lateral_speed`, reached through the heading within
`heading_time`; the steering that turns the kinematic bicycle at that rate (phi' = v tan(delta)
/ l, paper eq. 12), at most `max_steer`. Longitudinal: its speed held (a command of 0) and
bounded by the onboard safety layer (vehicle_sim.onboard_guard) toward every vehicle ahead in
a lane its body occupies: Gipps' car following, braking at most at the emergency deceleration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vehicle_sim.onboard_guard import MIN_SPEED, GuardAction, GuardSettings, guard_command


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


def fallback_lane(y: float, lane_width: float) -> float:
    """The centre the car goes to: the target lane's (y = lane_width) once its centre is over the
    line, else its own (y = 0)."""
    return lane_width if y > 0.5 * lane_width else 0.0


def fallback_steering(y: float, heading: float, v: float, y_ref: float, wheelbase: float, s: FallbackSettings) -> float:
    """The steering angle (rad) that brings the car toward the lane centre `y_ref` (module docstring)."""
    lateral = min(max((y_ref - y) / s.lateral_time, -s.max_lateral_speed), s.max_lateral_speed)
    speed = max(v, MIN_SPEED)
    wanted = math.asin(min(max(lateral / speed, -1.0), 1.0))
    yaw_rate = (wanted - heading) / s.heading_time
    return min(max(math.atan(yaw_rate * wheelbase / speed), -s.max_steer), s.max_steer)


def fallback_command(ego: int, traffic, y_ref: float, lane_width: float, wheelbase: float, s: FallbackSettings):
    """(acceleration, steering, the layer's action) for vehicle `ego` of `traffic` (lc_ros.messages.
    Vehicles: every vehicle as the state shows it) going to the lane centred at `y_ref`."""
    steer = fallback_steering(
        float(traffic.y_front[ego]), float(traffic.heading[ego]), float(traffic.v[ego]), y_ref, wheelbase, s
    )
    action: GuardAction = guard_command(
        0.0, ego, traffic.x_front, traffic.y, traffic.heading, traffic.v, traffic.a, traffic.length,
        traffic.width, lane_width, s.guard,
    )  # fmt: skip
    return action.accel, steer, action
