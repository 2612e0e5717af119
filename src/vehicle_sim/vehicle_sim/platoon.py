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

from vehicle_sim.car_following import (
    idm_acceleration_from,
    idm_parts,
    idm_rate_from,
    lcm_acceleration_from,
    lcm_parts,
    lcm_rate_from,
)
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


def split_lag(lag_steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A delay in steps as whole steps and the fraction between them (the rule both delay readers share)."""
    whole = np.floor(lag_steps + 1e-9).astype(np.int64)
    return whole, np.clip(lag_steps - whole, 0.0, 1.0)


def delayed_series(series: np.ndarray, before: np.ndarray, lag_steps: np.ndarray) -> np.ndarray:
    """Values at t_k - tau along axis -2 of `series` (..., K, n), as ReactionHistory reads them.

    `before` (..., n) is the value for every time before t_0 (the steady start); linear
    interpolation between the two stored steps around t_k - tau, as in the ring buffer.
    """
    whole, frac = split_lag(np.asarray(lag_steps, float))
    padded = np.concatenate([before[..., None, :], series], axis=-2)  # index j + 1 holds step j
    steps = np.arange(series.shape[-2])[:, None]
    newer = np.maximum(steps - whole + 1, 0)  # padded index of step k - whole (0: before t_0)
    older = np.maximum(newer - 1, 0)
    columns = np.arange(series.shape[-1])
    newer_value, older_value = padded[..., newer, columns], padded[..., older, columns]
    return newer_value + frac * (older_value - newer_value)


@dataclass
class ReactionHistory:
    """Ring buffer of the HV drivers' instantaneous LCM responses and their rates.

    The acceleration an HV applies at t is its response to the state at t - tau (eq. 1).
    tau need not be a multiple of dt: the value is interpolated linearly between the two
    stored steps around t - tau. Before enough history exists the oldest entry is used
    (the platoon is assumed to have been in that state before t = 0).

    Storage is flat, (K, M) with M = the state's size, so a delayed read is one gather.
    """

    dt: float
    reaction_time: np.ndarray  # (n,)
    response: np.ndarray  # (K, M)
    response_rate: np.ndarray  # (K, M)
    shape: tuple[int, ...]  # the state's shape (..., n)
    newest: int = 0  # index of the most recent entry
    _lag_whole: np.ndarray = field(init=False, repr=False)
    _lag_frac: np.ndarray = field(init=False, repr=False)
    _flat: np.ndarray = field(init=False, repr=False)  # (K, 2, M)

    def __post_init__(self) -> None:
        lag = np.broadcast_to(self.reaction_time / self.dt, self.shape).ravel()
        self._lag_whole, self._lag_frac = split_lag(lag)
        # flat indices into the (K, M) buffers of the two stored steps around t - tau,
        # [newer, older] per column, for each ring position of the newest entry
        depth, columns = self.response.shape[0], np.arange(lag.size)
        newest = np.arange(depth)[:, None]
        newer = (newest - self._lag_whole[None, :]) % depth
        self._flat = np.stack([newer, (newer - 1) % depth], axis=1) * lag.size + columns

    @classmethod
    def filled(cls, dt: float, reaction_time: np.ndarray, response: np.ndarray, rate: np.ndarray) -> ReactionHistory:
        depth = int(np.ceil(np.max(reaction_time, initial=0.0) / dt + 1e-9)) + 2
        flat_response, flat_rate = np.ravel(response), np.ravel(rate)
        return cls(
            dt,
            np.asarray(reaction_time, float),
            np.repeat(flat_response[None], depth, axis=0),
            np.repeat(flat_rate[None], depth, axis=0),
            np.shape(response),
        )

    def push(self, response: np.ndarray, rate: np.ndarray | None = None) -> None:
        depth = self.response.shape[0]
        self.newest = (self.newest + 1) % depth
        self.response[self.newest] = response.ravel()
        if rate is not None:
            self.response_rate[self.newest] = rate.ravel()

    def set_newest_rate(self, rate: np.ndarray) -> None:
        self.response_rate[self.newest] = rate.ravel()

    def _at_lag(self, buffer: np.ndarray) -> np.ndarray:
        newer, older = np.take(buffer, self._flat[self.newest])
        return (newer + self._lag_frac * (older - newer)).reshape(self.shape)

    def delayed_response(self) -> np.ndarray:
        """The response at t - tau per vehicle, t being the newest entry's time."""
        return self._at_lag(self.response)

    def delayed_rate(self) -> np.ndarray:
        return self._at_lag(self.response_rate)

    def delayed(self) -> tuple[np.ndarray, np.ndarray]:
        return self.delayed_response(), self.delayed_rate()


class Leaders:
    """Gathers of leader quantities for one topology (computed once per step)."""

    def __init__(self, leader: np.ndarray, params: DriverParams, shape: tuple[int, ...]):
        self.leader = leader
        self.has = leader >= 0
        self.index = np.where(self.has, leader, 0)
        self.one_topology = self.index.ndim == 1  # the common case: plain fancy indexing
        if not self.one_topology:
            self.index = np.broadcast_to(self.index, shape)
        self.length = np.where(self.has, params.length[self.index], 0.0)

    def pick(self, values: np.ndarray, missing) -> np.ndarray:
        """values[..., leader[..., i]] with `missing` (a value or an array) where there is no leader."""
        picked = values[..., self.index] if self.one_topology else np.take_along_axis(values, self.index, axis=-1)
        return np.where(self.has, picked, missing)


def model_responses(state: PlatoonState, params: DriverParams, leaders: Leaders):
    """Instantaneous LCM and IDM responses of every vehicle to `state`, and their parts."""
    spacing = leaders.pick(state.x, np.inf) - state.x
    v_l = leaders.pick(state.v, state.v)  # no leader: own speed, relative speed 0
    lcm = lcm_parts(state.v, v_l, spacing, leaders.length, params.lcm)
    idm = idm_parts(state.v, v_l, spacing, leaders.length, params.idm)
    responses = lcm_acceleration_from(lcm, state.v, params.lcm), idm_acceleration_from(idm, params.idm)
    return (*responses, (v_l, spacing, lcm, idm))


def model_jerks(state: PlatoonState, a: np.ndarray, params: DriverParams, leaders: Leaders, context):
    """Rates of the LCM and IDM responses, given the accelerations `a` at state.t."""
    v_l, spacing, lcm, idm = context
    a_l = leaders.pick(a, 0.0)
    return (
        lcm_rate_from(lcm, state.v, v_l, a, a_l, spacing, params.lcm),
        idm_rate_from(idm, state.v, a, a_l, params.idm),
    )


def _lcm_response_and_rate(state: PlatoonState, params: DriverParams, leaders: Leaders):
    """Every vehicle's LCM response to `state` and its rate given state.a (what a steady history holds)."""
    lcm, _, context = model_responses(state, params, leaders)
    lcm_rate, _ = model_jerks(state, state.a, params, leaders, context)
    return lcm, lcm_rate


def start_history(state: PlatoonState, params: DriverParams, leader: np.ndarray, dt: float) -> ReactionHistory:
    """A history as if the platoon had been in `state` forever (steady start)."""
    lcm, lcm_rate = _lcm_response_and_rate(state, params, Leaders(leader, params, state.x.shape))
    return ReactionHistory.filled(dt, params.reaction_time, lcm, lcm_rate)


def accelerations(state, params, leaders: Leaders, history, external_accel=None, jerks: bool = True):
    """Accelerations and jerks at state.t; pushes the HV responses into `history`.

    HV: the LCM response to the state at t - tau, and that response's rate; AV: IDM now;
    EXTERNAL: `external_accel` (finite; 0 where not given), jerk 0 (its driver knows it).
    jerks=False returns (a, None) and leaves the history's rates unset: the jerks do not
    feed back into the motion, so a caller that keeps every step can get them at once
    afterwards with `jerks_along` (the planner does; it is the same arithmetic).
    """
    lcm, idm, context = model_responses(state, params, leaders)
    external = 0.0 if external_accel is None else external_accel
    is_hv = params.model == HV
    is_av = params.model == AV
    # The rate of the newest response needs a(t), which for an HV with tau < dt depends on
    # that newest response: push it first, read the delayed accelerations, then fill in
    # the newest rate and read the delayed rates.
    history.push(lcm)
    a = np.where(is_hv, history.delayed_response(), np.where(is_av, idm, external))
    if not jerks:
        return a, None
    lcm_rate, idm_rate = model_jerks(state, a, params, leaders, context)
    history.set_newest_rate(lcm_rate)
    jerk = np.where(is_hv, history.delayed_rate(), np.where(is_av, idm_rate, 0.0))
    return a, jerk


def jerks_along(
    start: PlatoonState, x: np.ndarray, v: np.ndarray, a: np.ndarray, params: DriverParams, leaders: Leaders, dt: float
) -> np.ndarray:
    """The jerks `accelerations` would have returned at every step of a run, in one call.

    x, v (..., K, n) are the states at t_0..t_{K-1} and a (..., K, n) the accelerations
    applied from them (for EXTERNAL vehicles, the prescribed ones); `start` is the state
    the history was started from (`start_history`), which supplies the HV rates before t_0.
    Each model's rate is evaluated on its own vehicles' columns only (with this many steps
    the arithmetic, not numpy's per-call cost, is what counts); elementwise, so the values
    are those of the per-step path bit for bit (tested).
    """
    expanded = Leaders(leaders.leader, params, x.shape)
    v_l, spacing, a_l = expanded.pick(v, v), expanded.pick(x, np.inf) - x, expanded.pick(a, 0.0)
    jerk = np.zeros_like(a)
    hv, av = np.flatnonzero(params.model == HV), np.flatnonzero(params.model == AV)
    if hv.size:
        p, cols = params.subset(hv), (Ellipsis, hv)
        lcm = lcm_parts(v[cols], v_l[cols], spacing[cols], expanded.length[hv], p.lcm)
        rate = lcm_rate_from(lcm, v[cols], v_l[cols], a[cols], a_l[cols], spacing[cols], p.lcm)
        _, before = _lcm_response_and_rate(start, params, leaders)  # as start_history fills the history
        jerk[cols] = delayed_series(rate, before[cols], p.reaction_time / dt)
    if av.size:
        p, cols = params.subset(av), (Ellipsis, av)
        idm = idm_parts(v[cols], v_l[cols], spacing[cols], expanded.length[av], p.idm)
        jerk[cols] = idm_rate_from(idm, v[cols], a[cols], a_l[cols], p.idm)
    return jerk


def integrate(state: PlatoonState, a: np.ndarray, jerk: np.ndarray | None, dt: float) -> PlatoonState:
    """Ballistic step with stopping inside the step (speeds never negative)."""
    v_next = state.v + a * dt
    x_next = state.x + state.v * dt + (0.5 * dt * dt) * a
    stops = v_next < 0.0
    if stops.any():  # rare: a vehicle that would reverse stops where v = 0, v^2 / (2|a|) on
        x_next[stops] = state.x[stops] - state.v[stops] ** 2 / (2.0 * a[stops])
        v_next[stops] = 0.0
    return PlatoonState(state.t + dt, x_next, v_next, a, jerk)


def collisions(x: np.ndarray, params: DriverParams, leader: np.ndarray, leaders: Leaders | None = None) -> np.ndarray:
    """Mask of vehicles whose front-to-front spacing to their leader is <= the leader's length."""
    leaders = Leaders(leader, params, x.shape) if leaders is None else leaders
    return leaders.pick(x, np.inf) - x <= leaders.length


def step(state, params, leader, history, dt, external_accel=None):
    """Advance one step: (state at t + dt with a, jerk at t recorded, collision mask at t + dt).

    `leader` is the leader index array, or a `Leaders` built from it (reuse one while the
    topology does not change: it saves the gathers' set-up every step).
    """
    leaders = leader if isinstance(leader, Leaders) else Leaders(leader, params, state.x.shape)
    a, jerk = accelerations(state, params, leaders, history, external_accel)
    nxt = integrate(state, a, jerk, dt)
    return nxt, collisions(nxt.x, params, leaders.leader, leaders)
