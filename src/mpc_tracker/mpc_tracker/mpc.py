"""Linear time-varying MPC on OSQP that tracks a reference with the bicycle model (eq. 13-15).

Decision vector z = [x~_1 .. x~_Np, u~_0 .. u~_(Nc-1), eps]: predicted state errors
x~ = x - x_r (x, y, heading, speed), input errors u~ = u - u_r (acceleration, steering),
and the relaxation factor eps >= 0. The inputs are held after the control horizon.

    min  sum_k x~_k' Q x~_k + sum_j du_j' R du_j + sum_j u~_j' S u~_j + rho eps^2   (eq. 15)
    s.t. x~_(k+1) = A_k x~_k + B_k u~_k + d_k                   (eq. 13-14, linearised at the reference)
         u_min <= u_r + u~ <= u_max                              (acceleration, steering angle)
         |du_j| <= du_max (1 + eps)                              (jerk, steering rate; eps keeps it feasible)

with du_j = u_j - u_(j-1) the input increments (u_(-1): the command applied last step)
and d_k = x_r,k + dt f(x_r,k, u_r,k) - x_r,(k+1), the reference's own discretisation
residual, so that a consistent reference is predicted exactly. The QP is sparse and set
up once; every step updates OSQP's data in place (q, l, u and the dynamics entries of A)
and warm-starts from the previous solution shifted by one step.
"""

from __future__ import annotations

import signal
import time
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sparse

from mpc_tracker.reference import Reference
from vehicle_sim import bicycle

NX, NU = bicycle.STATE_SIZE, bicycle.INPUT_SIZE
SOLVED = (osqp.SolverStatus.OSQP_SOLVED,)


def wrap_angle(angle):
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


@dataclass
class MpcResult:
    """One control step: the command, how it was obtained, and the solver's figures."""

    accel: float  # m/s^2
    steer: float  # rad
    status: str  # OSQP's status text, or "fallback-shifted" / "fallback-brake"
    fallback: bool
    solve_time: float  # s, wall time of OSQP's solve
    iterations: int
    slack: float  # eps of the solution (0 when the increment bounds held)


@dataclass
class LtvMpc:
    """The tracker: call `control(state, reference window)` once per sample."""

    settings: dict
    problem: osqp.OSQP | None = None
    previous_command: np.ndarray | None = None  # (a, delta) applied last step
    previous_solution: np.ndarray | None = None
    fallback_count: int = 0
    steps: int = 0

    def __post_init__(self) -> None:
        s = self.settings
        self.dt = s["sample_time"]
        self.wheelbase = s["wheelbase"]
        self.np_, self.nc = s["prediction_horizon"], s["control_horizon"]
        b = s["bounds"]
        self.u_min = np.array([b["accel_min"], -b["steer_max"]])
        self.u_max = np.array([b["accel_max"], b["steer_max"]])
        self.du_max = np.array([b["jerk_max"] * self.dt, b["steer_rate_max"] * self.dt])
        self._du_max_flat = np.tile(self.du_max, self.nc)  # per input of the control horizon
        self.n_var = self.np_ * NX + self.nc * NU + 1
        self._build_pattern()

    def take_over(self, accel: float, steer: float = 0.0) -> None:
        """Stage switch at t_start: the command applied so far (IDM's acceleration, steering).

        The first tracker command then differs from it by at most one step's jerk and
        steering-rate bound, so the acceleration stays continuous across the switch.
        """
        self.previous_command = np.array([accel, steer], float)
        self.previous_solution = None

    def applied(self, accel: float) -> None:
        """The acceleration applied differs from the last command (the onboard safety layer bounded
        it): the next command's increment bound counts from what the car did."""
        if self.previous_command is not None:
            self.previous_command = np.array([accel, self.previous_command[1]], float)

    # -- indices -------------------------------------------------------------
    def _x(self, k: int) -> int:  # column of x~_k, k = 1..Np
        return (k - 1) * NX

    def _u(self, j: int) -> int:  # column of u~_j, j = 0..Nc-1
        return self.np_ * NX + j * NU

    @property
    def _eps(self) -> int:
        return self.n_var - 1

    # -- fixed structure -----------------------------------------------------
    def _build_pattern(self) -> None:
        """Rows/columns of every constraint entry in a fixed order, and the constant cost."""
        npred, nc = self.np_, self.nc
        rows, cols, const = [], [], []  # const: value, or None where it changes each step

        def add(r: int, c: int, value: float | None) -> None:
            rows.append(r)
            cols.append(c)
            const.append(value)

        # dynamics: x~_(k+1) - A_k x~_k - B_k u~_j(k) = d_k (+ A_0 x~_0 for k = 0)
        for k in range(npred):
            for i in range(NX):
                add(k * NX + i, self._x(k + 1) + i, 1.0)
        self._a_slice = slice(len(rows), None)
        for k in range(1, npred):
            for i in range(NX):
                for c in range(NX):
                    add(k * NX + i, self._x(k) + c, None)
        self._a_slice = slice(self._a_slice.start, len(rows))
        self._b_slice = slice(len(rows), None)
        for k in range(npred):
            j = min(k, nc - 1)
            for i in range(NX):
                for c in range(NU):
                    add(k * NX + i, self._u(j) + c, None)
        self._b_slice = slice(self._b_slice.start, len(rows))
        row = npred * NX
        # input bounds on u~_j
        self._bound_rows = row
        for j in range(nc):
            for c in range(NU):
                add(row, self._u(j) + c, 1.0)
                row += 1
        # increment bounds, upper and lower, relaxed by eps * du_max
        self._increment_rows = row
        for j in range(nc):
            for c in range(NU):
                for sign in (-1.0, 1.0):  # -: upper row (... - du eps <= du), +: lower row
                    add(row, self._u(j) + c, 1.0)
                    if j > 0:
                        add(row, self._u(j - 1) + c, -1.0)
                    add(row, self._eps, sign * self.du_max[c])
                    row += 1
        add(row, self._eps, 1.0)  # eps >= 0
        self.n_con = row + 1
        rows, cols = np.array(rows), np.array(cols)
        if len(set(zip(rows.tolist(), cols.tolist(), strict=True))) != rows.size:
            raise AssertionError("duplicate constraint entries")
        self._rows, self._cols = rows, cols
        self._const = np.array([0.0 if v is None else v for v in const])
        # CSC order of the COO entries: build once with their positions as data
        order = sparse.csc_matrix(
            (np.arange(1, rows.size + 1, dtype=float), (rows, cols)), shape=(self.n_con, self.n_var)
        )
        self._csc_order = order.data.astype(np.int64) - 1
        self._csc_indices, self._csc_indptr = order.indices, order.indptr
        self._P = self._cost_matrix()

    def _cost_matrix(self) -> sparse.csc_matrix:
        w = self.settings["weights"]
        q = np.array([w["x"], w["y"], w["heading"], w["v"]])
        r = np.array([w["accel_increment"], w["steer_increment"]])
        s = np.array([w["accel_deviation"], w["steer_deviation"]])
        # increments du = D u~ + c (D: first differences over the control horizon)
        nu_total = self.nc * NU
        D = sparse.eye(nu_total) - sparse.eye(nu_total, k=-NU)
        R = sparse.diags(np.tile(r, self.nc))
        # the cost's linear input term is 2 D' R c for the increments' constant part c; with R
        # diagonal (weights r) and D first differences that is 2 (w_j - w_(j+1)), w = r c,
        # computed elementwise in _step_data (no sparse products per step)
        self._increment_weights = np.tile(r, self.nc)
        u_block = D.T @ R @ D + sparse.diags(np.tile(s, self.nc))
        P = sparse.block_diag([sparse.diags(np.tile(q, self.np_)), u_block, sparse.diags([w["slack"]])])
        return sparse.triu(2.0 * P).tocsc()

    # -- one step ------------------------------------------------------------
    def _step_data(self, state: np.ndarray, ref: Reference):
        """Constraint values and bounds, and the linear cost, for this step's reference window."""
        npred, nc, dt = self.np_, self.nc, self.dt
        ref_x = np.stack([ref.x, ref.y, ref.heading, ref.v], axis=1)  # (Np+1, 4)
        ref_u = np.stack([ref.a, ref.steer], axis=1)[:npred]  # (Np, 2)
        A, B = bicycle.linearised(ref.heading[:npred], ref.v[:npred], ref.steer[:npred], self.wheelbase, dt)
        # eq. 12 at the reference points, (Np, 4)
        f = bicycle.derivative(ref_x[:-1].T, ref.a[:npred], ref.steer[:npred], self.wheelbase).T
        residual = ref_x[:-1] + dt * f - ref_x[1:]
        residual[:, 2] = wrap_angle(residual[:, 2])
        error0 = state - ref_x[0]
        error0[2] = wrap_angle(error0[2])
        values = self._const.copy()
        values[self._a_slice] = -A[1:].ravel()
        values[self._b_slice] = -B.ravel()
        rhs = residual.ravel().copy()
        rhs[:NX] += A[0] @ error0
        lower = np.full(self.n_con, -np.inf)
        upper = np.full(self.n_con, np.inf)
        lower[: npred * NX] = upper[: npred * NX] = rhs
        bounds = slice(self._bound_rows, self._bound_rows + nc * NU)
        lower[bounds] = (self.u_min - ref_u[:nc]).ravel()
        upper[bounds] = (self.u_max - ref_u[:nc]).ravel()
        previous = ref_u[0] if self.previous_command is None else self.previous_command
        increments_const = np.vstack([ref_u[0] - previous, np.diff(ref_u[:nc], axis=0)])  # (Nc, 2)
        du_const = increments_const.ravel()
        increments = slice(self._increment_rows, self._increment_rows + nc * NU * 2)
        upper[increments][0::2] = self._du_max_flat - du_const  # upper row of each pair
        lower[increments][1::2] = -self._du_max_flat - du_const  # lower row
        lower[-1] = 0.0
        q = np.zeros(self.n_var)
        weighted = self._increment_weights * du_const
        gradient = weighted.copy()
        gradient[:-NU] -= weighted[NU:]
        q[self.np_ * NX : self.np_ * NX + nc * NU] = 2.0 * gradient
        return values[self._csc_order], lower, upper, q, ref_u

    def control(self, state: np.ndarray, ref: Reference) -> MpcResult:
        """The command for `state` given the reference window ref (Np + 1 samples from now).

        Never raises on a solver failure: falls back to the previous solution shifted by
        one step, or, without one, to a safe braking command; counts and reports it.
        """
        self.steps += 1
        try:
            ax, lower, upper, q, ref_u = self._step_data(np.asarray(state, float), ref)
            if self.problem is None:
                A = sparse.csc_matrix((ax, self._csc_indices, self._csc_indptr), shape=(self.n_con, self.n_var))
                self.problem = osqp.OSQP()
                o = self.settings["osqp"]
                self.problem.setup(
                    self._P,
                    q,
                    A,
                    lower,
                    upper,
                    verbose=False,
                    warm_starting=True,
                    polishing=True,
                    max_iter=o["max_iter"],
                    eps_abs=o["eps_abs"],
                    eps_rel=o["eps_rel"],
                    time_limit=o["time_limit"],
                )
            else:
                self.problem.update(q=q, l=lower, u=upper, Ax=ax)
                if self.previous_solution is not None:
                    self.problem.warm_start(x=self._shifted(self.previous_solution))
            started = time.perf_counter()
            result = self.problem.solve(raise_error=False)  # a failed solve is handled below, never raised
            solve_time = time.perf_counter() - started
            if result.info.status_val == osqp.SolverStatus.OSQP_SIGINT:
                # OSQP takes a Ctrl-C that comes during its solve and returns; the process
                # (rclpy's handler, or Python's KeyboardInterrupt) must still get it
                signal.raise_signal(signal.SIGINT)
                # inherited ignored (a background job's child) only rclpy's handler takes it, from
                # its own thread and maybe after the next solve has begun: stop here, as Ctrl-C does
                raise KeyboardInterrupt
        except Exception as error:
            return self._fallback(ref, f"error: {error}", 0.0, 0)
        if result.info.status_val not in SOLVED or result.x is None or not np.all(np.isfinite(result.x)):
            return self._fallback(ref, result.info.status, solve_time, result.info.iter)
        u0 = ref_u[0] + result.x[self._u(0) : self._u(0) + NU]
        # the slack and the solver's tolerance may leave du a hair over its bound: the
        # applied command always keeps the hard jerk, steering-rate and input bounds
        command = self._within_bounds(u0)
        self.previous_command = command
        self.previous_solution = result.x.copy()
        return MpcResult(
            float(command[0]),
            float(command[1]),
            result.info.status,
            False,
            solve_time,
            result.info.iter,
            float(result.x[self._eps]),
        )

    def _within_bounds(self, command: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
        previous = self.previous_command if previous is None else previous
        if previous is not None:
            command = np.clip(command, previous - self.du_max, previous + self.du_max)
        return np.clip(command, self.u_min, self.u_max)

    def _shifted(self, z: np.ndarray) -> np.ndarray:
        """The previous solution moved one step on, its last element repeated."""
        xs = z[: self.np_ * NX].reshape(self.np_, NX)
        us = z[self.np_ * NX : self.np_ * NX + self.nc * NU].reshape(self.nc, NU)
        return np.concatenate([np.vstack([xs[1:], xs[-1:]]).ravel(), np.vstack([us[1:], us[-1:]]).ravel(), z[-1:]])

    def _fallback(self, ref: Reference, status: str, solve_time: float, iterations: int) -> MpcResult:
        self.fallback_count += 1
        previous = self.previous_command
        if self.previous_solution is not None and previous is not None:
            # the last plan's next input error, on today's reference
            us = self.previous_solution[self.np_ * NX : self.np_ * NX + self.nc * NU].reshape(self.nc, NU)
            command = np.array([ref.a[0], ref.steer[0]]) + us[min(1, self.nc - 1)]
            kind = "fallback-shifted"
            self.previous_solution = None  # shift once; a second failure brakes
        else:
            brake = -self.settings["fallback"]["brake_decel"]
            previous = np.array([0.0, ref.steer[0]]) if previous is None else previous
            command = np.array([brake, ref.steer[0]])
            kind = "fallback-brake"
        command = self._within_bounds(command, previous)
        self.previous_command = command
        return MpcResult(float(command[0]), float(command[1]), f"{kind} ({status})", True, solve_time, iterations, 0.0)
