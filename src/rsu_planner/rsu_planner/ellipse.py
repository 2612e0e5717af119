"""Collision ellipses (paper eq. 26) and the minimum distance between two of them.

Each vehicle's collision boundary is an ellipse centred on the vehicle centre, turned by
its heading, with semi-axes scale * (length/2, width/2). The paper's C_a = 2.5 m,
C_b = 1 m for a 5 m x 2 m vehicle leave the rectangle's corners outside:
(2.5/2.5)^2 + (1/1)^2 = 2 > 1. Scaling both semi-axes by sqrt(2) puts the corners on the
ellipse (2 * (1/2) = 1), the smallest-area ellipse that contains the rectangle; that is
the default scale.

Distance estimate (`ellipse_distance`): K points spread evenly in parametric angle on
ellipse 1; each is projected onto ellipse 2 by three Newton steps on the parametric angle
of the foot point (started at the radial projection), giving the point-to-ellipse
distance, negative inside; the minimum over the K points, and the same with the roles
swapped, is the estimate. Pairs whose lower bound (the larger of the bounding circles'
gap and the axis-aligned bounding boxes' gap; each ellipse lies inside both) is at least
`far` get that bound instead. The callers pass far = safety margin + FAR, so a pair that
could violate the margin is always estimated, and where the bound is used the constraint
is satisfied by more than FAR either way: feasibility is exactly that of the estimate
everywhere. The test suite checks the estimate against a dense reference
(`ellipse_distance_dense`) and the bound against the estimate.

The constraints need only the least distance over a trajectory: `closest_approach` gives
it, equal bit for bit to the minimum of `ellipse_distance`, skipping every block of samples,
every pair and every sample point whose lower bound already exceeds the least value found
(tested equal); several tracks side by side (the obstacles, the commitments) in one call.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit, prange
from vehicle_sim.numba_threads import use_fork_safe_threads

use_fork_safe_threads()

NEWTON_STEPS = 3
NEWTON_MIN_SLOPE = 1e-12  # |dh| below this is replaced by it (a flat spot of the foot-point equation)
FAR = 0.25  # m above the safety margin from which the cheap lower bound replaces the estimate
PRUNE_TOLERANCE = 1e-9  # m: an estimate outside an ellipse is never below its distance bound but for rounding
BLOCK = 8  # samples per block: the branch and bound bounds whole blocks before their pairs


def semi_axes(length, width, scale: float) -> tuple[np.ndarray, np.ndarray]:
    return scale * np.asarray(length, float) / 2.0, scale * np.asarray(width, float) / 2.0


@njit(cache=True)
def _circles_gap(x1, y1, a1, b1, x2, y2, a2, b2):
    """Gap between the bounding circles (radius = the larger semi-axis); negative when they overlap."""
    return math.hypot(x2 - x1, y2 - y1) - max(a1, b1) - max(a2, b2)


@njit(cache=True)
def _boxes_gap(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2):
    """Gap between the axis-aligned bounding boxes, -inf when they overlap (then it bounds nothing)."""
    c1, s1, c2, s2 = math.cos(h1), math.sin(h1), math.cos(h2), math.sin(h2)
    # half-extents of a turned ellipse's box: sqrt(a^2 cos^2 + b^2 sin^2) and sqrt(a^2 sin^2 + b^2 cos^2)
    gap_x = abs(x2 - x1) - math.hypot(a1 * c1, b1 * s1) - math.hypot(a2 * c2, b2 * s2)
    gap_y = abs(y2 - y1) - math.hypot(a1 * s1, b1 * c1) - math.hypot(a2 * s2, b2 * c2)
    if gap_x > 0.0 or gap_y > 0.0:
        return math.hypot(max(gap_x, 0.0), max(gap_y, 0.0))
    return -math.inf


@njit(cache=True)
def _lower_bound(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2):
    return max(_circles_gap(x1, y1, a1, b1, x2, y2, a2, b2), _boxes_gap(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2))


def lower_bound(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2):
    """A lower bound of the distance between two ellipses: the larger of the circles' and boxes' gaps."""
    return np.vectorize(_lower_bound, otypes=[float])(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2)


@njit(cache=True)
def _point_to_ellipse(u: float, w: float, a: float, b: float) -> float:
    """Signed distance from the point (u, w), in the ellipse's own frame, to the ellipse (a, b)."""
    t = math.atan2(w * a, u * b)  # radial projection's parametric angle
    k = a * a - b * b
    for _ in range(NEWTON_STEPS):
        sin, cos = math.sin(t), math.cos(t)
        h = k * sin * cos - u * a * sin + w * b * cos
        dh = k * (cos * cos - sin * sin) - u * a * cos - w * b * sin
        t = t - h / (dh if abs(dh) > NEWTON_MIN_SLOPE else NEWTON_MIN_SLOPE)
    distance = math.hypot(u - a * math.cos(t), w - b * math.sin(t))
    return -distance if (u / a) * (u / a) + (w / b) * (w / b) < 1.0 else distance


@njit(cache=True)
def _one_way(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, cos_phi, sin_phi) -> float:
    """min over the K points (cos_phi, sin_phi) on ellipse 1 of their signed distance to ellipse 2."""
    c1, s1, c2, s2 = math.cos(h1), math.sin(h1), math.cos(h2), math.sin(h2)
    best = math.inf
    for k in range(cos_phi.size):
        local_u, local_w = a1 * cos_phi[k], b1 * sin_phi[k]
        dx = x1 + c1 * local_u - s1 * local_w - x2
        dy = y1 + s1 * local_u + c1 * local_w - y2
        best = min(best, _point_to_ellipse(c2 * dx + s2 * dy, -s2 * dx + c2 * dy, a2, b2))
    return best


@njit(cache=True, inline="always")
def broadcast_at(values, r, c):
    """values[r, c] of a 2-d array broadcast along any axis of length 1 (compiled kernels' operands)."""
    return values[r if values.shape[0] > 1 else 0, c if values.shape[1] > 1 else 0]


@njit(cache=True)
def _grid_shape(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2):
    """(rows, cols) of the ten 2-d operands broadcast together."""
    rows = max(x1.shape[0], y1.shape[0], h1.shape[0], a1.shape[0], b1.shape[0], x2.shape[0], y2.shape[0],
               h2.shape[0], a2.shape[0], b2.shape[0])  # fmt: skip
    cols = max(x1.shape[1], y1.shape[1], h1.shape[1], a1.shape[1], b1.shape[1], x2.shape[1], y2.shape[1],
               h2.shape[1], a2.shape[1], b2.shape[1])  # fmt: skip
    return rows, cols


@njit(cache=True)
def _pair(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, r, c1, c2):
    """The ten scalars (x1, y1, h1, a1, b1, x2, y2, h2, a2, b2) of ellipse 1 at column c1 and
    ellipse 2 at column c2 of row r."""
    at = broadcast_at
    return (at(x1, r, c1), at(y1, r, c1), at(h1, r, c1), at(a1, r, c1), at(b1, r, c1),
            at(x2, r, c2), at(y2, r, c2), at(h2, r, c2), at(a2, r, c2), at(b2, r, c2))  # fmt: skip


@njit(cache=True)
def _pair_bound(p, far):
    """A pair's lower bound: the circles' gap; where it is below `far`, the larger of it and the boxes' gap."""
    gap = _circles_gap(p[0], p[1], p[3], p[4], p[5], p[6], p[8], p[9])
    if gap < far:
        gap = max(gap, _boxes_gap(*p))
    return gap


@njit(cache=True, parallel=True)
def _distances(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, far, cos_phi, sin_phi) -> np.ndarray:
    """`ellipse_distance` of every pair of the 2-d arrays (R, C) or (1, C), (R, 1), (1, 1)
    (broadcast), compiled: per pair the circles' gap; where it is below `far`, the larger of it
    and the boxes' gap; where that is below `far` too, the estimate (both ways, the smaller):
    2 K Newton projections of a few scalars each."""
    rows, cols = _grid_shape(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2)
    out = np.empty((rows, cols))
    for row in prange(rows):  # pairs are independent: threads change nothing but the time
        r = np.int64(row)  # (prange's index is unsigned: mixed with 0 it would turn float)
        for c in range(cols):
            p = _pair(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, r, c, c)
            gap = _pair_bound(p, far)
            if gap < far:
                forward = _one_way(*p, cos_phi, sin_phi)
                backward = _one_way(p[5], p[6], p[7], p[8], p[9], p[0], p[1], p[2], p[3], p[4], cos_phi, sin_phi)
                gap = min(forward, backward)
            out[r, c] = gap
    return out


@njit(cache=True)
def _one_way_below(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, cos_phi, sin_phi, best) -> float:
    """min(best, `_one_way`): a point outside ellipse 2 whose distance bound (to its bounding box
    and circle) exceeds `best` is left out; its estimate, a distance to a point on ellipse 2, is
    never below that bound (PRUNE_TOLERANCE covers the rounding), so the result is unchanged."""
    c1, s1, c2, s2 = math.cos(h1), math.sin(h1), math.cos(h2), math.sin(h2)
    for k in range(cos_phi.size):
        local_u, local_w = a1 * cos_phi[k], b1 * sin_phi[k]
        dx = x1 + c1 * local_u - s1 * local_w - x2
        dy = y1 + s1 * local_u + c1 * local_w - y2
        u, w = c2 * dx + s2 * dy, -s2 * dx + c2 * dy
        if (u / a2) * (u / a2) + (w / b2) * (w / b2) >= 1.0:
            box = math.hypot(max(abs(u) - a2, 0.0), max(abs(w) - b2, 0.0))
            if max(box, math.hypot(u, w) - max(a2, b2)) > best + PRUNE_TOLERANCE:
                continue
        best = min(best, _point_to_ellipse(u, w, a2, b2))
    return best


@njit(cache=True)
def _block_bound(x1, y1, a1, b1, x2, y2, a2, b2, r, first, last, offset):
    """A lower bound of every pair's circles' gap in one block of samples, ellipse 1 at columns
    first..last-1 and ellipse 2 at offset + those: the distance from 0 to the box round the
    centres' offsets over the block, less the largest sum of the radii (each ellipse lies in
    its circle; the offsets change little within a block, so the box is tight)."""
    at = broadcast_at
    dx_min, dy_min, dx_max, dy_max, radii = math.inf, math.inf, -math.inf, -math.inf, 0.0
    for k in range(first, last):
        dx, dy = at(x2, r, offset + k) - at(x1, r, k), at(y2, r, offset + k) - at(y1, r, k)
        dx_min, dx_max, dy_min, dy_max = min(dx_min, dx), max(dx_max, dx), min(dy_min, dy), max(dy_max, dy)
        radius_1 = max(at(a1, r, k), at(b1, r, k))
        radius_2 = max(at(a2, r, offset + k), at(b2, r, offset + k))
        radii = max(radii, radius_1 + radius_2)
    return math.hypot(max(dx_min, -dx_max, 0.0), max(dy_min, -dy_max, 0.0)) - radii


@njit(cache=True, parallel=True)
def _row_minima(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, far, cos_phi, sin_phi, period) -> np.ndarray:
    """The minimum of each row of `_distances`, equal to it, by branch and bound. Ellipse 1's
    operands have `period` columns (or 1), ellipse 2's `tracks` x `period` (or 1): several
    tracks side by side, each against ellipse 1's. Each track's samples fall in blocks of
    BLOCK; every block's bound (`_block_bound`) first; then block by block, nearest first:
    each pair's bound, and the estimates of the pairs whose bound is below `far` in the order
    of their bounds, point by point (`_one_way_below`), until a bound exceeds the least value
    found. A separated pair's value (its bound beyond `far`, else its estimate) is never below
    its bound nor a block's, so the pairs left out cannot hold the minimum; overlapping pairs
    (bound < 0) are always estimated."""
    rows, cols = _grid_shape(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2)
    tracks = cols // period
    per_track = (period + BLOCK - 1) // BLOCK
    out = np.empty(rows)
    for row in prange(rows):
        r = np.int64(row)
        blocks = np.empty(tracks * per_track)
        for t in range(tracks):
            for j in range(per_track):
                first, last = j * BLOCK, min((j + 1) * BLOCK, period)
                blocks[t * per_track + j] = _block_bound(x1, y1, a1, b1, x2, y2, a2, b2, r, first, last, t * period)
        bounds = np.empty(BLOCK)
        near = np.empty(BLOCK, np.int64)
        best = math.inf
        for block in np.argsort(blocks):  # nearest first
            if blocks[block] >= 0.0 and blocks[block] > best + PRUNE_TOLERANCE:
                break
            t, j = block // per_track, block % per_track
            n_near = 0
            for k in range(j * BLOCK, min((j + 1) * BLOCK, period)):
                gap = _pair_bound(_pair(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, r, k, t * period + k), far)
                if gap >= far:  # `_distances` keeps the bound there
                    best = min(best, gap)
                else:
                    near[n_near], bounds[n_near] = k, gap
                    n_near += 1
            for i in np.argsort(bounds[:n_near]):
                if bounds[i] >= 0.0 and bounds[i] > best + PRUNE_TOLERANCE:
                    break
                p = _pair(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, r, near[i], t * period + near[i])
                best = _one_way_below(*p, cos_phi, sin_phi, best)
                best = _one_way_below(
                    p[5], p[6], p[7], p[8], p[9], p[0], p[1], p[2], p[3], p[4], cos_phi, sin_phi, best
                )
        out[r] = best
    return out


def _kernel_arguments(values, points: int, samples: int | None = None):
    """The ten operands as 2-d arrays (broadcast by the kernels), their broadcast shape, the sample
    angles' cos, sin. With `samples`, ellipse 2's last axis holds that many samples of tracks
    side by side (2-d operands only), the shape's last axis."""
    values = [np.asarray(v, float) for v in values]
    if samples is None:
        shape = np.broadcast_shapes(*(v.shape for v in values))
    else:
        shape = (*np.broadcast_shapes(*((*v.shape[:-1], 1) for v in values))[:-1], samples)
    if len(shape) <= 2:  # (the planner's case) each as a 2-d array, broadcast by the kernel
        grid = [v.reshape((1,) * (2 - v.ndim) + v.shape) for v in values]
    else:
        grid = [np.broadcast_to(v, shape).reshape(-1, shape[-1]) for v in values]
    return (grid, shape, *_sample_angles(points))


@functools.cache
def _sample_angles(points: int) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of the K parametric angles spread evenly on an ellipse (read-only, shared)."""
    phi = np.linspace(0.0, 2.0 * np.pi, points, endpoint=False)
    cos_phi, sin_phi = np.cos(phi), np.sin(phi)
    cos_phi.flags.writeable = sin_phi.flags.writeable = False
    return cos_phi, sin_phi


def ellipse_distance(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, points: int = 32, far: float = FAR) -> np.ndarray:
    """Estimated minimum distance between ellipses, negative when they overlap; broadcasts."""
    grid, shape, cos_phi, sin_phi = _kernel_arguments((x1, y1, h1, a1, b1, x2, y2, h2, a2, b2), points)
    return _distances(*grid, float(far), cos_phi, sin_phi).reshape(shape)


def closest_approach(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, points: int = 32, far: float = FAR) -> np.ndarray:
    """`ellipse_distance(...).min(axis=-1)`, equal to it with far fewer estimates: the least
    distance over a trajectory's samples (the last axis) for every row.

    Ellipse 2's operands may hold several tracks side by side, T K samples against ellipse 1's
    K (the least over all of them: each track as if ellipse 1's were tiled T times)."""
    values = (x1, y1, h1, a1, b1, x2, y2, h2, a2, b2)
    widths = [np.shape(v)[-1] if np.ndim(v) else 1 for v in values]
    period, samples = max(widths[:5]), max(widths[5:])
    if 1 < period < samples:  # tracks side by side (2-d operands, each of its side's width or 1)
        if (
            samples % period
            or max(np.ndim(v) for v in values) > 2
            or not (set(widths[:5]) <= {1, period} and set(widths[5:]) <= {1, samples})
        ):
            raise ValueError(f"ellipse 2's widths {widths[5:]} are no tracks of ellipse 1's {period} side by side")
        grid, shape, cos_phi, sin_phi = _kernel_arguments(values, points, samples)
    else:
        grid, shape, cos_phi, sin_phi = _kernel_arguments(values, points)
        period = shape[-1] if shape else 1
        if period == 0:  # no samples: nothing is near
            return np.full(shape[:-1], np.inf)
    return _row_minima(*grid, float(far), cos_phi, sin_phi, period).reshape(shape[:-1])


def ellipse_distance_dense(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, samples: int = 4000) -> float:
    """Reference for one pair, by brute force: both boundaries at `samples` points.

    Separated: the minimum distance between the two point sets (converges to the exact
    distance as samples grow). Overlapping: minus the deepest boundary point of either
    ellipse inside the other, found by a fine search along the other's boundary.
    """

    def boundary(x, y, h, a, b):
        t = np.linspace(0.0, 2 * math.pi, samples, endpoint=False)
        u, w = a * np.cos(t), b * np.sin(t)
        return np.stack([x + math.cos(h) * u - math.sin(h) * w, y + math.sin(h) * u + math.cos(h) * w], axis=1)

    def inside(points, x, y, h, a, b):
        dx, dy = points[:, 0] - x, points[:, 1] - y
        u = math.cos(h) * dx + math.sin(h) * dy
        w = -math.sin(h) * dx + math.cos(h) * dy
        return (u / a) ** 2 + (w / b) ** 2 < 1.0

    p1, p2 = boundary(x1, y1, h1, a1, b1), boundary(x2, y2, h2, a2, b2)
    in2, in1 = inside(p1, x2, y2, h2, a2, b2), inside(p2, x1, y1, h1, a1, b1)
    if not in2.any() and not in1.any():
        best = math.inf
        for chunk in np.array_split(p1, min(8, samples)):  # chunks bound the pairwise array's memory
            best = min(best, float(np.min(np.hypot(*(chunk[:, None, :] - p2[None, :, :]).transpose(2, 0, 1)))))
        return best
    depth = 0.0
    if in2.any():
        inner = p1[in2]
        depth = max(
            depth, float(np.max(np.min(np.hypot(*(inner[:, None, :] - p2[None, :, :]).transpose(2, 0, 1)), axis=1)))
        )
    if in1.any():
        inner = p2[in1]
        depth = max(
            depth, float(np.max(np.min(np.hypot(*(inner[:, None, :] - p1[None, :, :]).transpose(2, 0, 1)), axis=1)))
        )
    return -depth
