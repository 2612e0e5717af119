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
"""

from __future__ import annotations

import math

import numpy as np

NEWTON_STEPS = 3
FAR = 0.25  # m above the safety margin from which the cheap lower bound replaces the estimate


def semi_axes(length, width, scale: float) -> tuple[np.ndarray, np.ndarray]:
    return scale * np.asarray(length, float) / 2.0, scale * np.asarray(width, float) / 2.0


def _circles_gap(x1, y1, a1, b1, x2, y2, a2, b2):
    """Gap between the bounding circles (radius = the larger semi-axis); negative when they overlap."""
    return np.hypot(x2 - x1, y2 - y1) - np.maximum(a1, b1) - np.maximum(a2, b2)


def _boxes_gap(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2):
    """Gap between the axis-aligned bounding boxes, -inf when they overlap (then it bounds nothing)."""
    c1, s1, c2, s2 = np.cos(h1), np.sin(h1), np.cos(h2), np.sin(h2)
    # half-extents of a turned ellipse's box: sqrt(a^2 cos^2 + b^2 sin^2) and sqrt(a^2 sin^2 + b^2 cos^2)
    gap_x = np.abs(x2 - x1) - np.hypot(a1 * c1, b1 * s1) - np.hypot(a2 * c2, b2 * s2)
    gap_y = np.abs(y2 - y1) - np.hypot(a1 * s1, b1 * c1) - np.hypot(a2 * s2, b2 * c2)
    separated = (gap_x > 0.0) | (gap_y > 0.0)
    return np.where(separated, np.hypot(np.maximum(gap_x, 0.0), np.maximum(gap_y, 0.0)), -np.inf)


def lower_bound(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2):
    """A lower bound of the distance between two ellipses: the larger of the circles' and boxes' gaps."""
    circles = _circles_gap(x1, y1, a1, b1, x2, y2, a2, b2)
    return np.maximum(circles, _boxes_gap(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2))


def _point_to_ellipse(u, w, a, b):
    """Signed distance from points (u, w), in the ellipse's own frame, to the ellipse (a, b)."""
    t = np.arctan2(w * a, u * b)  # radial projection's parametric angle
    k = a * a - b * b
    for _ in range(NEWTON_STEPS):
        sin, cos = np.sin(t), np.cos(t)
        h = k * sin * cos - u * a * sin + w * b * cos
        dh = k * (cos * cos - sin * sin) - u * a * cos - w * b * sin
        t = t - h / np.where(np.abs(dh) > 1e-12, dh, 1e-12)
    foot_u, foot_w = a * np.cos(t), b * np.sin(t)
    distance = np.hypot(u - foot_u, w - foot_w)
    inside = (u / a) ** 2 + (w / b) ** 2 < 1.0
    return np.where(inside, -distance, distance)


def _one_way(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, points):
    """min over K points on ellipse 1 of their signed distance to ellipse 2; inputs (P,), result (P,)."""
    phi = np.linspace(0.0, 2.0 * np.pi, points, endpoint=False)
    cos_phi, sin_phi = np.cos(phi), np.sin(phi)
    local_u = a1[:, None] * cos_phi
    local_w = b1[:, None] * sin_phi
    c1, s1 = np.cos(h1)[:, None], np.sin(h1)[:, None]
    px = x1[:, None] + c1 * local_u - s1 * local_w
    py = y1[:, None] + s1 * local_u + c1 * local_w
    c2, s2 = np.cos(h2)[:, None], np.sin(h2)[:, None]
    dx, dy = px - x2[:, None], py - y2[:, None]
    u = c2 * dx + s2 * dy
    w = -s2 * dx + c2 * dy
    return _point_to_ellipse(u, w, a2[:, None], b2[:, None]).min(axis=1)


def ellipse_distance(x1, y1, h1, a1, b1, x2, y2, h2, a2, b2, points: int = 32, far: float = FAR) -> np.ndarray:
    """Estimated minimum distance between ellipses, negative when they overlap; broadcasts."""
    arrays = np.broadcast_arrays(*(np.asarray(v, float) for v in (x1, y1, h1, a1, b1, x2, y2, h2, a2, b2)))
    shape = arrays[0].shape
    x1, y1, h1, a1, b1, x2, y2, h2, a2, b2 = (v.ravel() for v in arrays)
    # the bound in two stages, each on fewer pairs: circles (cheap) for all, boxes where circles are near
    result = _circles_gap(x1, y1, a1, b1, x2, y2, a2, b2)
    near = np.flatnonzero(result < far)
    if near.size:
        pick = [v[near] for v in (x1, y1, h1, a1, b1, x2, y2, h2, a2, b2)]
        result[near] = np.maximum(result[near], _boxes_gap(*pick))
    close = np.flatnonzero(result < far)
    if close.size:
        pick = [v[close] for v in (x1, y1, h1, a1, b1, x2, y2, h2, a2, b2)]
        forward = _one_way(*pick, points)
        backward = _one_way(*pick[5:], *pick[:5], points)
        result[close] = np.minimum(forward, backward)
    return result.reshape(shape)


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
        for chunk in np.array_split(p1, 8):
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
