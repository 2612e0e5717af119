"""Stepping a mixed platoon: one step function for the simulator node, whole-scenario
runs, and the planner's vectorised predictions.

State arrays have shape (..., n): n vehicles, with any leading batch shape (the planner
uses (N, n) for N candidate plans). `leader[..., i]` is the index of vehicle i's leader
(-1: none); the caller changes it when the topology changes (a lane change).

Integration: ballistic, step dt (0.1 s by default):
    x(t+dt) = x + v dt + a dt^2 / 2,   v(t+dt) = v + a dt,
with a vehicle that would reverse stopping inside the step instead (x += -v^2/(2a),
v = 0), so speeds never go negative. Accelerations at t come from the state at t (AV,
IDM) or from the state at t - tau (HV, LCM; see ReactionHistory). The arithmetic of a
step is compiled (vehicle_sim.kernels.step_rows); this module keeps the state, the
history and the topology, and hands their arrays to it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vehicle_sim import kernels
from vehicle_sim.car_following import lcm_acceleration, lcm_jerk
from vehicle_sim.parameters import DriverParams

NO_LEADER = -1


@dataclass
class PlatoonState:
    """Positions (m), speeds (m/s), accelerations (m/s^2) and jerks (m/s^3), shape (..., n).

    `demand`: after a step, the acceleration each model asked for before the physical bound
    (equal to `a` where the bound did not act); None before any step.
    """

    t: float
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    jerk: np.ndarray
    demand: np.ndarray | None = None

    def copy(self) -> PlatoonState:
        demand = None if self.demand is None else self.demand.copy()
        return PlatoonState(self.t, self.x.copy(), self.v.copy(), self.a.copy(), self.jerk.copy(), demand)


def split_lag(lag_steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A delay in steps as whole steps and the fraction between them (the rule both delay readers share)."""
    whole = np.floor(lag_steps + 1e-9).astype(np.int64)
    return whole, np.clip(lag_steps - whole, 0.0, 1.0)


@dataclass
class ReactionHistory:
    """Ring buffer of the HV drivers' instantaneous LCM responses and their rates.

    The acceleration an HV applies at t is its response to the state at t - tau (eq. 1).
    tau need not be a multiple of dt: the value is interpolated linearly between the two
    stored steps around t - tau. Before enough history exists the oldest entry is used
    (the platoon is assumed to have been in that state before t = 0).

    Storage is flat, (K, M) with M = the state's size; `_ring_rows` holds, for each ring
    position of the newest entry, the rows of the two stored steps every column reads
    (kernels.delayed).
    """

    dt: float
    reaction_time: np.ndarray  # (n,)
    response: np.ndarray  # (K, M)
    response_rate: np.ndarray  # (K, M)
    shape: tuple[int, ...]  # the state's shape (..., n)
    newest: int = 0  # index of the most recent entry
    _lag_frac: np.ndarray = field(init=False, repr=False)
    _ring_rows: np.ndarray = field(init=False, repr=False)  # (K, 2, M)

    def __post_init__(self) -> None:
        lag = np.broadcast_to(self.reaction_time / self.dt, self.shape).ravel()
        lag_whole, self._lag_frac = split_lag(lag)
        # rows of the (K, M) buffers of the two stored steps around t - tau, [newer, older]
        # per column, for each ring position of the newest entry
        depth = self.response.shape[0]
        newest = np.arange(depth)[:, None]
        newer = (newest - lag_whole[None, :]) % depth
        self._ring_rows = np.ascontiguousarray(np.stack([newer, (newer - 1) % depth], axis=1), dtype=np.int64)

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

    def kernel_arrays(self) -> tuple:
        """(response, response_rate, newest, delayed-read rows, lag fractions) as the compiled step takes them."""
        return self.response, self.response_rate, self.newest, self._ring_rows, self._lag_frac

    def delayed(self) -> tuple[np.ndarray, np.ndarray]:
        """The response and its rate at t - tau per vehicle, t being the newest entry's time,
        read as the compiled step reads them (for inspection and tests)."""
        rows, columns = self._ring_rows, range(self._lag_frac.size)
        return tuple(
            np.array([kernels.delayed(buffer, rows, self.newest, self._lag_frac, c) for c in columns]).reshape(
                self.shape
            )
            for buffer in (self.response, self.response_rate)
        )


class Leaders:
    """Gathers of leader quantities for one topology: `leader` (n,) holds for every row."""

    def __init__(self, leader: np.ndarray, params: DriverParams, shape: tuple[int, ...]):
        if leader.ndim != 1:
            raise ValueError(f"leader must be one index per vehicle, shape (n,); got {leader.shape}")
        self.has = leader >= 0
        self.index = np.where(self.has, leader, 0)
        self.length = np.where(self.has, params.length[self.index], 0.0)
        # what the compiled step reads: (rows, n) leader index (-1: none) and leader length
        shape = tuple(shape) if len(shape) else (1,)
        self.rows_index = _rows(np.where(self.has, leader, -1), shape, np.int64)
        self.rows_length = _rows(self.length, shape)

    def pick(self, values: np.ndarray, missing) -> np.ndarray:
        """values[..., leader[i]] with `missing` (a value or an array) where there is no leader."""
        return np.where(self.has, values[..., self.index], missing)


def lcm_response_and_rate(state: PlatoonState, params: DriverParams, leaders: Leaders):
    """Every vehicle's LCM response to `state` and its rate given state.a (what a steady history holds)."""
    spacing = leaders.pick(state.x, np.inf) - state.x
    v_l = leaders.pick(state.v, state.v)  # no leader: own speed, relative speed 0
    a_l = leaders.pick(state.a, 0.0)
    response = lcm_acceleration(state.v, v_l, spacing, leaders.length, params.lcm)
    return response, lcm_jerk(state.v, v_l, state.a, a_l, spacing, leaders.length, params.lcm)


def start_history(
    state: PlatoonState, params: DriverParams, leader: np.ndarray, dt: float, shape: tuple[int, ...] | None = None
) -> ReactionHistory:
    """A history as if the platoon had been in `state` forever (steady start); with `shape`,
    the history of that many platoons which all had `state`'s past (it broadcasts to `shape`)."""
    lcm, lcm_rate = lcm_response_and_rate(state, params, Leaders(leader, params, state.x.shape))
    if shape is not None:
        lcm, lcm_rate = np.broadcast_to(lcm, shape), np.broadcast_to(lcm_rate, shape)
    return ReactionHistory.filled(dt, params.reaction_time, lcm, lcm_rate)


def _rows(values, shape: tuple[int, ...], dtype=float) -> np.ndarray:
    """`values` broadcast to the state's shape as a writable C-contiguous (rows, n) array: always
    the same array type, so that the compiled kernels have one signature (a read-only or strided
    operand would make numba compile another, seconds, in the middle of a run)."""
    return np.array(np.broadcast_to(values, shape), dtype=dtype, order="C").reshape(-1, shape[-1])


def model_codes(params: DriverParams) -> np.ndarray:
    return np.ascontiguousarray(params.model, dtype=np.int64)


def advance(state, params, leaders: Leaders, history: ReactionHistory, dt: float, external_accel=None) -> PlatoonState:
    """One step of the compiled kernel: the state at t + dt, with the a and jerk applied over it.

    HV: the LCM response to the state at t - tau, and that response's rate; AV: IDM or ACC
    now (ACC sees its leader's `state.a`), plus `external_accel` (the driver's noise), both
    bounded to [-emergency_decel, A]; EXTERNAL: `external_accel` (finite; 0 where not
    given), jerk 0 (its driver knows it).
    """
    shape = state.x.shape
    external = np.zeros(shape) if external_accel is None else external_accel
    x, v, a, jerk, demand, history.newest = kernels.step_rows(
        _rows(state.x, shape),
        _rows(state.v, shape),
        _rows(state.a, shape),
        leaders.rows_index,
        leaders.rows_length,
        model_codes(params),
        params.kernel_table,
        _rows(external, shape),
        *history.kernel_arrays(),
        dt,
    )
    return PlatoonState(state.t + dt, *(q.reshape(shape) for q in (x, v, a, jerk)), demand=demand.reshape(shape))


def collisions(x: np.ndarray, params: DriverParams, leader) -> np.ndarray:
    """Mask of vehicles whose front-to-front spacing to their leader is <= the leader's length.

    `leader` is the leader index array or a `Leaders` built from it.
    """
    leaders = leader if isinstance(leader, Leaders) else Leaders(leader, params, x.shape)
    return leaders.pick(x, np.inf) - x <= leaders.length


class PrescribedLeaderRuns:
    """Runs of `shape` (M, n) platoons, column 0 prescribed, that all share one past, topology
    and parameters: the planner's populations from one planning state. The set-up every run
    repeats (the steady history from `past`, the leaders' gathers) is made once here."""

    def __init__(self, past: PlatoonState, params: DriverParams, leader: np.ndarray, dt: float, shape):
        self.shape, self.dt = tuple(shape), dt
        self.history = start_history(past, params, leader, dt, self.shape)
        self.leaders = Leaders(leader, params, self.shape)
        self.model, self.table = model_codes(params), params.kernel_table

    def __call__(self, start: PlatoonState, lead_x, lead_v, lead_a, hold_last: bool = False):
        """x, v (M, K+1, n) and a, jerk (M, K, n) from `start` (`run_with_prescribed_leader`);
        `hold_last`: a, jerk (M, K+1, n), the last step's values held at t_K."""
        history = self.history  # the kernel writes its ring buffers: each run gets its own copy
        x, v, a, jerk, _ = kernels.run_prescribed_leader(
            _rows(start.x, self.shape),
            _rows(start.v, self.shape),
            _rows(start.a, self.shape),
            self.leaders.rows_index,
            self.leaders.rows_length,
            self.model,
            self.table,
            history.response.copy(),
            history.response_rate.copy(),
            *history.kernel_arrays()[2:],
            self.dt,
            *(_rows(q, np.shape(q)) for q in (lead_x, lead_v, lead_a)),
            hold_last,
        )
        return x, v, a, jerk


def run_with_prescribed_leader(
    start: PlatoonState,
    params: DriverParams,
    leader: np.ndarray,
    dt: float,
    lead_x,
    lead_v,
    lead_a,
    history_state: PlatoonState | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """K steps from `start` (M, n), column 0 prescribed by lead_x, lead_v, lead_a (M, K+1): the
    planner's prediction of a population, in one compiled call.

    Returns x, v (M, K+1, n) at t_0..t_K and a, jerk (M, K, n) at t_0..t_(K-1), equal bit for
    bit to K calls of `step` with the prescription set after each (tested). The history
    starts steady (`start_history`) in `history_state` (default `start`): the state the
    drivers saw before t_0, which differs from `start` when column 0 is a new leader from
    t_0 on (a delayed driver cannot react to it before then); it may be one platoon's (n,)
    past shared by every row; column 0 must be EXTERNAL.
    """
    past = start if history_state is None else history_state
    return PrescribedLeaderRuns(past, params, leader, dt, start.x.shape)(start, lead_x, lead_v, lead_a)


def step(state, params, leader, history, dt, external_accel=None):
    """Advance one step: (state at t + dt with a, jerk at t recorded, collision mask at t + dt).

    `leader` is the leader index array, or a `Leaders` built from it (reuse one while the
    topology does not change: it saves the gathers' set-up every step).
    """
    leaders = leader if isinstance(leader, Leaders) else Leaders(leader, params, state.x.shape)
    nxt = advance(state, params, leaders, history, dt, external_accel)
    return nxt, collisions(nxt.x, params, leaders)
