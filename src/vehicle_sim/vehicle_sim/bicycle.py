"""Kinematic bicycle model about the rear axle (paper eq. 12), the plant of AV_LC.

State (x, y, heading phi, speed v) of the rear-axle centre; inputs longitudinal
acceleration a and front-wheel steering angle delta:
    x' = v cos(phi),  y' = v sin(phi),  phi' = v tan(delta) / l,  v' = a.
Eq. 12 has v_r as an input; here the speed is a state driven by a, so that the tracker
commands acceleration (what the simulator and the jerk bound need). Integration: classic
4th-order Runge-Kutta over one sample with the inputs held (zero-order hold); speeds are
kept non-negative, and a speed below STANDSTILL_SPEED is a stopped car (0): braking that eases
off as it stops (the onboard layer's, the MPC's) otherwise leaves speeds like 1e-168 m/s, at
which a follower's LCM rate came out NaN.
"""

from __future__ import annotations

import numpy as np

STATE_SIZE = 4  # x, y, phi, v
INPUT_SIZE = 2  # a, delta
X, Y, PHI, V = range(STATE_SIZE)
ACCEL, STEER = range(INPUT_SIZE)
STANDSTILL_SPEED = 1e-6  # m/s: slower than this, the car stands


def derivative(state: np.ndarray, accel, steer, wheelbase: float) -> np.ndarray:
    """Eq. 12 (with v' = a): time derivative of (x, y, phi, v).

    state (4,) with scalar inputs (the plant, every RK4 stage: kept cheap), or (4, k) with
    inputs (k,) for k points at once (the MPC's reference).
    """
    _, _, phi, v = state
    return np.array([v * np.cos(phi), v * np.sin(phi), v * np.tan(steer) / wheelbase, accel])


def step(state: np.ndarray, accel: float, steer: float, wheelbase: float, dt: float) -> np.ndarray:
    """One RK4 step of length dt with the inputs held."""
    k1 = derivative(state, accel, steer, wheelbase)
    k2 = derivative(state + 0.5 * dt * k1, accel, steer, wheelbase)
    k3 = derivative(state + 0.5 * dt * k2, accel, steer, wheelbase)
    k4 = derivative(state + dt * k3, accel, steer, wheelbase)
    nxt = state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    nxt[V] = nxt[V] if nxt[V] >= STANDSTILL_SPEED else 0.0
    return nxt


def linearised(phi_r, v_r, steer_r, wheelbase: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Euler-discretised error model about a reference point (eq. 13-14, with the speed state).

    Returns A (..., 4, 4) and B (..., 4, 2) for arrays of reference points:
    A = I + dt [[0,0,-v sin phi, cos phi],[0,0,v cos phi, sin phi],[0,0,0,tan delta / l],[0,0,0,0]],
    B = dt [[0,0],[0,0],[0, v / (l cos^2 delta)],[1,0]]. Eq. 14's columns for (v, delta) are
    the last column of A and the second of B here.
    """
    phi_r, v_r, steer_r = np.broadcast_arrays(*(np.asarray(a, float) for a in (phi_r, v_r, steer_r)))
    shape = phi_r.shape
    A = np.zeros((*shape, STATE_SIZE, STATE_SIZE))
    A[..., [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
    A[..., X, PHI] = -v_r * np.sin(phi_r) * dt
    A[..., X, V] = np.cos(phi_r) * dt
    A[..., Y, PHI] = v_r * np.cos(phi_r) * dt
    A[..., Y, V] = np.sin(phi_r) * dt
    A[..., PHI, V] = np.tan(steer_r) / wheelbase * dt
    B = np.zeros((*shape, STATE_SIZE, INPUT_SIZE))
    B[..., PHI, STEER] = v_r / (wheelbase * np.cos(steer_r) ** 2) * dt
    B[..., V, ACCEL] = dt
    return A, B
