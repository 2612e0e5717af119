"""Macroscopic metrics of §V.C: Edie's generalised definitions (eq. 27-29) and total travel time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SECONDS_PER_HOUR = 3600.0
METRES_PER_KM = 1000.0


@dataclass
class EdieResult:
    """Per-vehicle distance (m) and time (s) inside A, and Edie's flow, density, speed."""

    distance: np.ndarray
    time: np.ndarray
    area: float  # |A| (m s)

    @property
    def total_distance(self) -> float:
        return float(self.distance.sum())

    @property
    def total_time(self) -> float:
        return float(self.time.sum())

    @property
    def flow(self) -> float:
        """Eq. 27: q = d(A) / |A| (veh/h)."""
        return self.total_distance / self.area * SECONDS_PER_HOUR

    @property
    def density(self) -> float:
        """Eq. 29: k = t(A) / |A| (veh/km)."""
        return self.total_time / self.area * METRES_PER_KM

    @property
    def speed(self) -> float:
        """Eq. 28: v = d(A) / t(A) (m/s); q = k v by construction."""
        return self.total_distance / self.total_time if self.total_time > 0 else float("nan")


def edie_from_totals(total_distance: float, total_time: float, length: float, duration: float) -> EdieResult:
    """Edie's metrics from totals (e.g. the paper's Table 1) over an L x T rectangle."""
    return EdieResult(np.array([total_distance]), np.array([total_time]), length * duration)


def edie_from_trajectories(
    t: np.ndarray, x: np.ndarray, x_range: tuple[float, float], t_range: tuple[float, float]
) -> EdieResult:
    """Distance and time of each vehicle inside A = x_range x t_range, from samples.

    t: (k,) sample times; x: (k, n) positions. Each sample interval [t_k, t_k+1) counts
    towards A when its start point (t_k, x_k) lies in A (the paper's 0.1 s bookkeeping);
    distances are the positions' increments over those intervals.
    """
    (x_low, x_high), (t_low, t_high) = x_range, t_range
    start_t = t[:-1, None]
    start_x = x[:-1]
    inside = (start_t >= t_low) & (start_t < t_high) & (start_x >= x_low) & (start_x < x_high)
    dx = np.diff(x, axis=0)
    dt = np.diff(t)[:, None]
    return EdieResult(
        (dx * inside).sum(axis=0),
        (np.broadcast_to(dt, dx.shape) * inside).sum(axis=0),
        (x_high - x_low) * (t_high - t_low),
    )


def crossing_times(t: np.ndarray, x: np.ndarray, x_section: float) -> np.ndarray:
    """Time each vehicle first reaches x_section (linear interpolation; NaN if never)."""
    result = np.full(x.shape[1], np.nan)
    for j in range(x.shape[1]):
        beyond = np.flatnonzero(x[:, j] >= x_section)
        if beyond.size:
            k = beyond[0]
            if k == 0:
                result[j] = t[0]
            else:
                fraction = (x_section - x[k - 1, j]) / (x[k, j] - x[k - 1, j])
                result[j] = t[k - 1] + fraction * (t[k] - t[k - 1])
    return result


def total_travel_time(crossings: np.ndarray, t_reference: float) -> float:
    """Sum over vehicles of (crossing time - t_reference) (s); NaN if one never crosses."""
    return float(np.sum(crossings - t_reference))


@dataclass
class TravelTimeComparison:
    """Total travel time of the rear vehicles through a cross-section, with and without the lane change."""

    x_section: float  # m
    vehicles: np.ndarray  # columns compared
    with_lane_change: float  # s, sum of crossing times - t_reference
    without_lane_change: float  # s

    @property
    def difference(self) -> float:
        return self.with_lane_change - self.without_lane_change


def rear_travel_time(
    t_lc: np.ndarray,
    x_lc: np.ndarray,
    t_base: np.ndarray,
    x_base: np.ndarray,
    columns: np.ndarray,
    x_section: float,
    t_reference: float,
) -> TravelTimeComparison:
    """§V.C's TTT: the given vehicles' total time to reach x_section in both runs (s).

    The paper takes the rear 20 target-lane vehicles behind the gap and a cross-section
    200 m downstream of the lane-change start; the caller picks `columns` and `x_section`.
    """
    with_lc = total_travel_time(crossing_times(t_lc, x_lc[:, columns], x_section), t_reference)
    without = total_travel_time(crossing_times(t_base, x_base[:, columns], x_section), t_reference)
    return TravelTimeComparison(x_section, np.asarray(columns), with_lc, without)
