"""A planned lane change driven as a car drives it: along the planned path, guarded by IDM.

The offline work-zone runs drive each RSU plan without the ROS graph's MPC: the vehicle
moves sideways as the plan's lateral quintic says, at no steeper than MAX_HEADING to the road
(a car that goes slower than planned takes longer, and never moves sideways at a standstill), its
speed tracks the plan's speed profile (the plan's acceleration plus a speed feedback), and it
never accelerates beyond what its IDM allows behind the nearest vehicle ahead in a lane its
body overlaps and in the lane it moves into (a leader that brakes, a queue; a vehicle beside
it is no leader), bounded at its emergency deceleration and by the onboard safety layer
(`vehicle_sim.onboard_guard`, as the node graph's tracker bounds its commands). Where the next step's lateral move
would overlap another vehicle (one that moved in beside it), or leave its body over the lane
line with its centre short of it without room in the target lane for as long as its centre
needs to get over (`room_to_enter`, at most STRADDLE_TIME), it holds its lateral position (or, over
the line already, moves back into its lane) and drives straight until that space is clear; the
lateral motion then continues from where it was left. The lane change ends with the lateral quintic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from rsu_planner.quintic import quintic_coefficients
from vehicle_sim.car_following import IdmParams, idm_acceleration_scalar
from vehicle_sim.onboard_guard import GuardSettings, guard_command

SPEED_GAIN = 1.0  # 1/s: the speed feedback on the plan's profile
MAX_HEADING = math.radians(30.0)  # the steepest it moves sideways relative to the road (a car at low speed)


def poly(c, tau: float, derivative: int = 0) -> float:
    """A quintic's value (or derivative) at tau; coefficients lowest order first."""
    c = np.asarray(c, float)
    for _ in range(derivative):
        c = c[1:] * np.arange(1, c.size)
    return float(np.polyval(c[::-1], tau))


def guarded_accel(accel: float, rows, headings, closure, lane_width: float, guard: GuardSettings) -> float:
    """`accel` of the vehicle rows[0] through the onboard safety layer (vehicle_sim.onboard_guard) toward everyone
    ahead in a lane its body occupies; rows (x_front, y, v, length, width) in road coordinates, their
    headings; `closure` (start, length) or None: a standing obstacle on the origin lane."""
    if closure is not None:
        rows = [*rows, (closure[0] + closure[1], 0.0, 0.0, closure[1], rows[0][4])]
        headings = [*headings, 0.0]
    x, y, v, lengths, widths = (np.array(column, float) for column in zip(*rows, strict=True))
    heading = np.array(headings, float)
    return guard_command(accel, 0, x, y, heading, v, np.zeros_like(x), lengths, widths, lane_width, guard).accel


@dataclass
class PathFollower:
    """One lane change from its start: x, v the front bumper's position and speed (m, m/s)."""

    t_start: float
    duration: float
    x_coeffs: np.ndarray  # longitudinal quintic in tau = t - t_start, from (x, v, a) at t_start
    y_coeffs: np.ndarray  # lateral, in the planner's frame (0 = origin lane centre)
    x: float
    v: float
    idm: IdmParams
    max_accel: float  # the plan's acceleration bound (m/s^2)
    emergency_decel: float  # m/s^2
    guard: GuardSettings | None = None  # the onboard safety layer (vehicle_sim.onboard_guard), if on
    held: int = field(default=0, init=False)  # steps the lateral motion was held
    holding: bool = field(default=False, init=False)  # held in the last step

    @classmethod
    def from_plan(
        cls, plan, x: float, v: float, a: float, idm: IdmParams, max_accel: float, emergency_decel: float, guard=None
    ):
        """From a plan message (t_start, t_end, its quintics), re-anchored at the vehicle's actual
        (x, v, a) at t_start: the longitudinal quintic of the same duration, distance and end speed."""
        duration = plan.t_end - plan.t_start
        distance = poly(plan.x_coeffs, duration) - poly(plan.x_coeffs, 0.0)
        v_end = poly(plan.x_coeffs, duration, 1)
        x_coeffs = quintic_coefficients(x, v, a, x + distance, v_end, 0.0, duration)
        return cls(plan.t_start, duration, np.asarray(x_coeffs), np.asarray(plan.y_coeffs, float), x, v, idm,
                   max_accel, emergency_decel, guard)  # fmt: skip

    def __post_init__(self):
        self.y = poly(self.y_coeffs, 0.0)
        self.tau_lateral = 0.0  # how far its lateral motion has come along the plan's (s)
        self.last_heading = 0.0

    @property
    def done(self) -> bool:
        return self.tau_lateral >= self.duration - 1e-9

    def step(self, t_next: float, dt: float, others, width: float, length: float, lane_width: float, closure=None):
        """Advance to t_next among `others` ((x_front, y, speed, length, width) each, this frame);
        `closure` as `path_leader`'s. Returns the acceleration applied."""
        # the nearest ahead in its lane and in the lane it moves into: a merging driver watches both,
        # and keeps the gap IDM wants to each (the more restrictive wins)
        end_y = poly(self.y_coeffs, self.duration)
        leaders = [path_leader(self.x, y, width, others, lane_width, closure) for y in (self.y, end_y)]
        x_before = self.x
        tau = min(max(t_next - dt - self.t_start, 0.0), self.duration)
        if tau < self.duration:
            a = poly(self.x_coeffs, tau, 2) + SPEED_GAIN * (poly(self.x_coeffs, tau, 1) - self.v)
        else:  # at the plan's end speed
            a = SPEED_GAIN * (poly(self.x_coeffs, self.duration, 1) - self.v)
        a = min(a, self.max_accel)
        for leader in leaders:
            if leader is not None:
                lead_x, lead_v, lead_length = leader
                a = min(a, idm_acceleration_scalar(self.v, lead_v, lead_x - self.x, lead_length, self.idm))
        a = max(a, -self.emergency_decel)
        if self.guard is not None:
            a = self._guarded(a, others, width, length, lane_width, closure)
        v_next = max(self.v + a * dt, 0.0)
        if v_next == 0.0 and a < 0:  # it stops within the step: ballistic to the stop
            self.x += 0.5 * self.v * self.v / -a if self.v > 0 else 0.0
            a = -self.v / dt
        else:
            self.x += 0.5 * (self.v + v_next) * dt
        self.v = v_next
        # lateral: the plan's y(tau) at no more than MAX_HEADING to the road (a car moves sideways
        # only as it moves on), held where it would close in on a vehicle beside it or straddle
        # the lane line without room (then back, if it already does)
        tau_next = min(self.tau_lateral + dt, self.duration)
        wanted = poly(self.y_coeffs, tau_next) - self.y
        dx = self.x - x_before
        room = dx * math.tan(MAX_HEADING)
        move = float(np.clip(wanted, -room, room))
        line = 0.5 * lane_width
        straddling = self.y + 0.5 * width > line > self.y  # its body over the lane line, its centre not
        blocked = self.y + move + 0.5 * width > line > self.y + move and not self._may_straddle(
            line - (self.y + move), length, others, lane_width
        )
        self.holding = abs(move) > 0 and (blocked or closes_in(self.x, self.y, self.y + move, length, width, others))
        back = -min(room, self.y + 0.5 * width - line)  # no room over the line: back into its own lane
        if (
            self.holding
            and blocked
            and straddling
            and not closes_in(self.x, self.y, self.y + back, length, width, others)
        ):
            move = back
        elif self.holding:
            move = 0.0
        if self.holding:
            self.held += 1
        elif abs(wanted) > 1e-12:
            self.tau_lateral += (tau_next - self.tau_lateral) * min(abs(move) / abs(wanted), 1.0)
        else:
            self.tau_lateral = tau_next
        self.y += move
        self.last_heading = math.atan2(move, dx) if dx > 1e-9 else 0.0
        return a

    def _guarded(self, a: float, others, width: float, length: float, lane_width: float, closure) -> float:
        """`a` through the onboard safety layer, as the tracker applies it to the node graph's AV_LC."""
        rows = [(self.x, self.y, self.v, length, width), *others]
        headings = [self.last_heading, *(0.0 for _ in others)]
        return guarded_accel(a, rows, headings, closure, lane_width, self.guard)

    def _may_straddle(self, to_centre: float, length: float, others, lane_width: float) -> bool:
        """Whether its body may be over the lane line with its centre `to_centre` m short of it.
        A lane model without sublanes shows it to the target lane only once its centre is over,
        so the target lane's follower must have room for that long: `room_to_enter` with a
        headway of the time its centre needs at its speed (at least REAR_HEADWAY, at most
        STRADDLE_TIME), checked every step while it straddles."""
        lateral_speed = self.v * math.tan(MAX_HEADING)
        unseen = to_centre / lateral_speed if lateral_speed > 0 else math.inf
        return unseen <= STRADDLE_TIME and room_to_enter(
            self.x, self.v, length, others, lane_width, max(REAR_HEADWAY, unseen)
        )

    def lateral(self) -> tuple[float, float]:
        """(y, its heading over the last step: along the road while held or standing)."""
        return self.y, self.last_heading


def path_leader(x: float, y: float, width: float, others, lane_width: float, closure: tuple[float, float] | None):
    """The nearest vehicle ahead that the body at (x, y) of `width` overlaps laterally: (front x,
    speed, length), or None. `others`: iterable of (x_front, y, speed, length, width) in the same
    frame; `closure`: (start x, length) of a closed origin lane (y = 0), a standing obstacle. A
    vehicle whose rear is not ahead of the front bumper x is beside it, not ahead (`closes_in`'s)."""
    best = None
    for other_x, other_y, other_v, other_length, other_width in others:
        if other_x - other_length <= x or abs(other_y - y) >= 0.5 * (width + other_width) + LEADER_MARGIN:
            continue
        if best is None or other_x < best[0]:
            best = (other_x, other_v, other_length)
    if closure is not None and x < closure[0] and y - 0.5 * width < 0.5 * lane_width:
        blocked = (closure[0] + closure[1], 0.0, closure[1])
        if best is None or blocked[0] - blocked[2] < best[0] - best[2]:
            best = blocked
    return best


LATERAL_CLEARANCE = 0.8  # m kept beside another vehicle before moving closer to it (next to a car in the
# adjacent lane: its own body stays in its lane)
ENTER_GAP = 10.0  # m free ahead in the target lane before its body crosses the lane line (a stopping
# queue there must not leave it straddling the line, unseen by a lane model without sublanes)
REAR_JAM, REAR_HEADWAY, REAR_DECEL = 2.0, 1.0, 4.0  # m, s, m/s^2: the gap left to the vehicle behind
LEADER_MARGIN = 0.3  # m of lateral overlap margin within which a vehicle ahead is its leader
LONGITUDINAL_CLEARANCE = 1.0  # m kept ahead of and behind it
STRADDLE_TIME = 6.0  # s at most with its body over the lane line and its centre not (see _may_straddle)


def room_to_enter(x: float, v: float, length: float, others, lane_width: float, headway: float = REAR_HEADWAY) -> bool:
    """Whether the target lane (y = lane_width) has room for a front bumper at x, speed v, to cross
    the lane line: ENTER_GAP free ahead (a queue there may stop), and behind a gap the vehicle
    there can keep: REAR_JAM + its speed x `headway` (default REAR_HEADWAY) + its closing
    speed^2 / (2 REAR_DECEL)."""
    for other_x, other_y, other_v, other_length, _ in others:
        if abs(other_y - lane_width) >= 0.5 * lane_width:
            continue
        if other_x > x and other_x - other_length - x < ENTER_GAP:
            return False
        closing = max(other_v - v, 0.0)
        needed = REAR_JAM + other_v * headway + closing * closing / (2.0 * REAR_DECEL)
        if other_x <= x and x - length - other_x < needed:
            return False
    return True


def closes_in(x: float, y: float, y_next: float, length: float, width: float, others) -> bool:
    """Whether moving from y to y_next brings the body (front bumper x) laterally closer to one of
    `others` beside it (overlapping it along the road, with the clearances) than the clearance allows."""
    for other_x, other_y, _, other_length, other_width in others:
        beside = x + LONGITUDINAL_CLEARANCE > other_x - other_length and other_x + LONGITUDINAL_CLEARANCE > x - length
        near = abs(other_y - y_next) < 0.5 * (width + other_width) + LATERAL_CLEARANCE
        if beside and near and abs(other_y - y_next) < abs(other_y - y):
            return True
    return False


def heading_angle(heading: float) -> float:
    """SUMO's angle (degrees clockwise from north) of a heading (radians from +x)."""
    return 90.0 - math.degrees(heading)
