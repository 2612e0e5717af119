"""The reference the tracker follows: time-sampled x, y, heading, speed, acceleration and
steering angle, from any source; built here from a lane-change plan's quintics.

After the plan ends the reference continues as lane keeping on the target lane centre
at the final speed, so the tracker can run past t_end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial


@dataclass
class Reference:
    """Samples at t[k] (s): x, y (m), heading (rad), v (m/s), a (m/s^2), steer (rad)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    v: np.ndarray
    a: np.ndarray
    steer: np.ndarray

    def window(self, t_now: float, count: int, dt: float) -> Reference:
        """`count` samples at t_now + k dt, k = 0..count-1; beyond the end, lane keeping."""
        times = t_now + dt * np.arange(count)
        end = self.t[-1]
        inside = np.minimum(times, end)
        beyond = np.maximum(times - end, 0.0)
        sample = {name: np.interp(inside, self.t, getattr(self, name)) for name in ("x", "y", "heading", "v")}
        return Reference(
            t=times,
            x=sample["x"] + self.v[-1] * beyond * np.cos(self.heading[-1]),
            y=sample["y"] + self.v[-1] * beyond * np.sin(self.heading[-1]),
            heading=sample["heading"],
            v=sample["v"],
            a=np.where(beyond > 0, 0.0, np.interp(inside, self.t, self.a)),
            steer=np.where(beyond > 0, 0.0, np.interp(inside, self.t, self.steer)),
        )


def reference_from_samples(t, x, y, vx, vy, ax, ay, wheelbase: float) -> Reference:
    """A reference from sampled motion: heading = atan2(y', x') (eq. 9), speed = |(x', y')|,
    acceleration = d speed / dt, steering angle atan(l kappa) from the path curvature
    kappa = (x' y'' - y' x'') / speed^3."""
    speed = np.hypot(vx, vy)
    safe = np.maximum(speed, 1e-6)
    curvature = (vx * ay - vy * ax) / safe**3
    return Reference(
        t=np.asarray(t, float),
        x=np.asarray(x, float),
        y=np.asarray(y, float),
        heading=np.arctan2(vy, vx),
        v=speed,
        a=(vx * ax + vy * ay) / safe,
        steer=np.arctan(wheelbase * curvature),
    )


def reference_from_quintic(
    x_coeffs: np.ndarray,
    y_coeffs: np.ndarray,
    t_start: float,
    t_end: float,
    dt: float,
    wheelbase: float,
    hold_after: float = 0.0,
) -> Reference:
    """Sample the plan x(tau), y(tau), tau = t - t_start (eq. 9), at dt from t_start to t_end + hold_after;
    past t_end, lane keeping at the final speed and heading (no acceleration, no steering)."""
    steps = round((t_end + hold_after - t_start) / dt)
    tau = np.minimum(dt * np.arange(steps + 1), t_end - t_start)
    after = dt * np.arange(steps + 1) - tau  # time past t_end: lane keeping
    dx, ddx = polynomial.polyder(x_coeffs, 1), polynomial.polyder(x_coeffs, 2)
    dy, ddy = polynomial.polyder(y_coeffs, 1), polynomial.polyder(y_coeffs, 2)
    vx, vy = polynomial.polyval(tau, dx), polynomial.polyval(tau, dy)
    moving = after > 0
    ax, ay = (np.where(moving, 0.0, polynomial.polyval(tau, d)) for d in (ddx, ddy))
    ref = reference_from_samples(
        t_start + dt * np.arange(steps + 1),
        polynomial.polyval(tau, x_coeffs) + vx * after,
        polynomial.polyval(tau, y_coeffs) + vy * after,
        vx, vy, ax, ay, wheelbase,
    )  # fmt: skip
    return ref
