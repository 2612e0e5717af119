"""Stepping a mixed platoon: one step function for the simulator node, whole-scenario
runs, and the planner's vectorised predictions.

State arrays have shape (..., n): n vehicles, with any leading batch shape (the planner
uses (N, n) for N candidate plans). `leader[..., i]` is the index of vehicle i's leader
(-1: none); the caller changes it when the topology changes (a lane change).

Integration: ballistic, step dt (0.1 s by default):
    x(t+dt) = x + v dt + a dt^2 / 2,   v(t+dt) = v + a dt,
with a vehicle that would reverse stopping inside the step instead (x += -v^2/(2a),
v = 0), so speeds never go negative. Accelerations at t come from the state at t (AV,
IDM) or from the state at t - tau (HV, LCM; see ReactionHistory).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vehicle_sim.car_following import idm_acceleration, idm_jerk, lcm_acceleration, lcm_jerk
from vehicle_sim.parameters import AV, HV, DriverParams

NO_LEADER = -1


@dataclass
class PlatoonState:
    """Positions (m), speeds (m/s), accelerations (m/s^2) and jerks (m/s^3), shape (..., n)."""

    t: float
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    jerk: np.ndarray

    def copy(self) -> PlatoonState:
        return PlatoonState(self.t, self.x.copy(), self.v.copy(), self.a.copy(), self.jerk.copy())


@dataclass
class ReactionHistory:
    """Ring buffer of the HV drivers' instantaneous LCM responses and their rates.

    The acceleration an HV applies at t is its response to the state at t - tau (eq. 1).
    tau need not be a multiple of dt: the value is interpolated linearly between the two
    stored steps around t - tau. Before enough history exists the oldest entry is used
    (the platoon is assumed to have been in that state before t = 0).
    """

    dt: float
    reaction_time: np.ndarray  # (n,)
    response: np.ndarray  # (K, ..., n)
    response_rate: np.ndarray  # (K, ..., n)
    newest: int = 0  # index of the most recent entry
    _lag_whole: np.ndarray = field(init=False, repr=False)
    _lag_frac: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        lag = self.reaction_time / self.dt
        self._lag_whole = np.floor(lag + 1e-9).astype(np.int64)
        self._lag_frac = np.clip(lag - self._lag_whole, 0.0, 1.0)

    @classmethod
    def filled(cls, dt: float, reaction_time: np.ndarray, response: np.ndarray, rate: np.ndarray) -> ReactionHistory:
        depth = int(np.ceil(np.max(reaction_time, initial=0.0) / dt + 1e-9)) + 2
        return cls(
            dt,
            np.asarray(reaction_time, float),
            np.repeat(response[None], depth, axis=0),
            np.repeat(rate[None], depth, axis=0),
        )

    def push(self, response: np.ndarray, rate: np.ndarray) -> None:
        self.newest = (self.newest + 1) % self.response.shape[0]
        self.response[self.newest] = response
        self.response_rate[self.newest] = rate

    def delayed(self) -> tuple[np.ndarray, np.ndarray]:
        """(response, rate) at t - tau per vehicle, t being the newest entry's time."""
        depth = self.response.shape[0]
        i0 = (self.newest - self._lag_whole) % depth
        i1 = (i0 - 1) % depth
        columns = np.arange(self.response.shape[-1])
        w = self._lag_frac

        def at_lag(buffer: np.ndarray) -> np.ndarray:
            # buffer[i0[c], ..., c] for every vehicle column c (advanced indices go first)
            newer = np.moveaxis(buffer[i0, ..., columns], 0, -1)
            older = np.moveaxis(buffer[i1, ..., columns], 0, -1)
            return (1.0 - w) * newer + w * older

        return at_lag(self.response), at_lag(self.response_rate)

    def copy(self) -> ReactionHistory:
        return ReactionHistory(
            self.dt,
            self.reaction_time,
            self.response.copy(),
            self.response_rate.copy(),
            self.newest,
        )


def leader_state(values: np.ndarray, leader: np.ndarray, missing: float) -> np.ndarray:
    """values[..., leader[..., i]] with `missing` where there is no leader."""
    has = leader >= 0
    picked = np.take_along_axis(values, np.broadcast_to(np.where(has, leader, 0), values.shape), axis=-1)
    return np.where(has, picked, missing)


def model_responses(state: PlatoonState, params: DriverParams, leader: np.ndarray):
    """Instantaneous LCM and IDM responses (accelerations) of every vehicle to `state`."""
    x_l = leader_state(state.x, leader, np.inf)
    v_l = leader_state(state.v, leader, 0.0)
    v_l = np.where(leader >= 0, v_l, state.v)  # no leader: relative speed 0
    len_l = leader_state(np.broadcast_to(params.length, state.x.shape), leader, 0.0)
    spacing = x_l - state.x
    p = params
    lcm = lcm_acceleration(
        state.v,
        v_l,
        spacing,
        len_l,
        p.max_accel,
        p.desired_speed,
        p.decel,
        p.leader_decel,
        p.reaction_time,
        p.jam_distance,
    )
    idm = idm_acceleration(
        state.v,
        v_l,
        spacing,
        len_l,
        p.max_accel,
        p.desired_speed,
        p.comfort_decel,
        p.time_headway,
        p.jam_distance,
        p.s1,
        p.delta,
    )
    return lcm, idm, (v_l, spacing, len_l)


def model_jerks(state: PlatoonState, a: np.ndarray, params: DriverParams, leader: np.ndarray, context):
    """Rates of the LCM and IDM responses, given the accelerations `a` at state.t."""
    v_l, spacing, len_l = context
    a_l = leader_state(a, leader, 0.0)
    p = params
    lcm = lcm_jerk(
        state.v,
        v_l,
        a,
        a_l,
        spacing,
        len_l,
        p.max_accel,
        p.desired_speed,
        p.decel,
        p.leader_decel,
        p.reaction_time,
        p.jam_distance,
    )
    idm = idm_jerk(
        state.v,
        v_l,
        a,
        a_l,
        spacing,
        len_l,
        p.max_accel,
        p.desired_speed,
        p.comfort_decel,
        p.time_headway,
        p.jam_distance,
        p.s1,
        p.delta,
    )
    return lcm, idm


def start_history(state: PlatoonState, params: DriverParams, leader: np.ndarray, dt: float) -> ReactionHistory:
    """A history as if the platoon had been in `state` forever (steady start)."""
    lcm, _, context = model_responses(state, params, leader)
    lcm_rate, _ = model_jerks(state, state.a, params, leader, context)
    return ReactionHistory.filled(dt, params.reaction_time, lcm, lcm_rate)


def accelerations(state, params, leader, history, external_accel=None):
    """Accelerations and jerks at state.t; pushes the HV responses into `history`.

    HV: the LCM response to the state at t - tau, and that response's rate; AV: IDM now;
    EXTERNAL: `external_accel` (0 where not given or NaN), jerk 0 (its driver knows it).
    """
    lcm, idm, context = model_responses(state, params, leader)
    external = np.zeros_like(state.x) if external_accel is None else np.nan_to_num(external_accel)
    is_hv = params.model == HV
    is_av = params.model == AV
    # The rate of the newest response needs a(t), which for an HV with tau < dt depends on
    # that newest response: push it first, read the delayed accelerations, then fill in
    # the newest rate and read the delayed rates.
    history.push(lcm, np.zeros_like(lcm))
    delayed, _ = history.delayed()
    a = np.where(is_hv, delayed, np.where(is_av, idm, external))
    lcm_rate, idm_rate = model_jerks(state, a, params, leader, context)
    history.response_rate[history.newest] = lcm_rate
    _, delayed_rate = history.delayed()
    jerk = np.where(is_hv, delayed_rate, np.where(is_av, idm_rate, 0.0))
    return a, jerk


def integrate(state: PlatoonState, a: np.ndarray, jerk: np.ndarray, dt: float) -> PlatoonState:
    """Ballistic step with stopping inside the step (speeds never negative)."""
    v_next = state.v + a * dt
    stops = v_next < 0.0
    # a vehicle that would reverse stops where v = 0: distance v^2 / (2 |a|)
    safe_a = np.where(stops, a, -1.0)
    x_next = np.where(
        stops,
        state.x - state.v * state.v / (2.0 * safe_a),
        state.x + state.v * dt + 0.5 * a * dt * dt,
    )
    return PlatoonState(state.t + dt, x_next, np.maximum(v_next, 0.0), a, jerk)


def collisions(x: np.ndarray, params: DriverParams, leader: np.ndarray) -> np.ndarray:
    """Mask of vehicles whose front-to-front spacing to their leader is <= the leader's length."""
    spacing = leader_state(x, leader, np.inf) - x
    return spacing <= leader_state(np.broadcast_to(params.length, x.shape), leader, 0.0)


def step(state, params, leader, history, dt, external_accel=None):
    """Advance one step: (state at t + dt with a, jerk at t recorded, collision mask at t + dt)."""
    a, jerk = accelerations(state, params, leader, history, external_accel)
    nxt = integrate(state, a, jerk, dt)
    return nxt, collisions(nxt.x, params, leader)
