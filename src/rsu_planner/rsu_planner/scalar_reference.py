"""Plain one-candidate reference of `evaluation.evaluate`: loops and `math`, no arrays.

The readable version of the planner's evaluation. Tests require both to agree to 1e-9;
`paretolane bench plan` reports how much faster the vectorised one is.
"""

from __future__ import annotations

import math

from vehicle_sim.scalar_platoon import ScalarPlatoon

from rsu_planner.ellipse import FAR
from rsu_planner.state import PlanningState


def _quintic(p0, v0, a0, p1, v1, a1, T):
    dp = p1 - (p0 + v0 * T + 0.5 * a0 * T * T)
    dv = v1 - (v0 + a0 * T)
    da = a1 - a0
    return [
        p0,
        v0,
        0.5 * a0,
        (10 * dp - 4 * dv * T + 0.5 * da * T * T) / T**3,
        (-15 * dp + 7 * dv * T - da * T * T) / T**4,
        (6 * dp - 3 * dv * T + 0.5 * da * T * T) / T**5,
    ]


def _poly(c, t, derivative):
    total = 0.0
    for power in range(derivative, 6):
        factor = 1.0
        for d in range(derivative):
            factor *= power - d
        total += c[power] * factor * t ** (power - derivative)
    return total


def _point_to_ellipse(u, w, a, b):
    t = math.atan2(w * a, u * b)
    k = a * a - b * b
    for _ in range(3):
        h = k * math.sin(t) * math.cos(t) - u * a * math.sin(t) + w * b * math.cos(t)
        dh = k * (math.cos(t) ** 2 - math.sin(t) ** 2) - u * a * math.cos(t) - w * b * math.sin(t)
        t -= h / (dh if abs(dh) > 1e-12 else 1e-12)
    d = math.hypot(u - a * math.cos(t), w - b * math.sin(t))
    return -d if (u / a) ** 2 + (w / b) ** 2 < 1 else d


def _ellipse_gap(e1, e2, points, far):
    (x1, y1, h1, a1, b1), (x2, y2, h2, a2, b2) = e1, e2
    circles = math.hypot(x2 - x1, y2 - y1) - max(a1, b1) - max(a2, b2)
    if circles >= far:  # as ellipse_distance: the boxes are looked at only where the circles are near
        return circles
    half_x = math.hypot(a1 * math.cos(h1), b1 * math.sin(h1)) + math.hypot(a2 * math.cos(h2), b2 * math.sin(h2))
    half_y = math.hypot(a1 * math.sin(h1), b1 * math.cos(h1)) + math.hypot(a2 * math.sin(h2), b2 * math.cos(h2))
    gap_x, gap_y = abs(x2 - x1) - half_x, abs(y2 - y1) - half_y
    separated = gap_x > 0 or gap_y > 0
    bound = max(circles, math.hypot(max(gap_x, 0.0), max(gap_y, 0.0))) if separated else circles
    if bound >= far:
        return bound
    best = math.inf
    for (xa, ya, ha, aa, ba), (xb, yb, hb, ab, bb) in ((e1, e2), (e2, e1)):
        for k in range(points):
            phi = 2 * math.pi * k / points
            lu, lw = aa * math.cos(phi), ba * math.sin(phi)
            px = xa + math.cos(ha) * lu - math.sin(ha) * lw
            py = ya + math.sin(ha) * lu + math.cos(ha) * lw
            dx, dy = px - xb, py - yb
            u = math.cos(hb) * dx + math.sin(hb) * dy
            w = -math.sin(hb) * dx + math.cos(hb) * dy
            best = min(best, _point_to_ellipse(u, w, ab, bb))
    return best


def _safety(v, v_leader, gap, costs):
    dv = v_leader - v
    active = dv < 0 if costs["safety_sign"] == "approaching" else dv >= 0
    if costs["safety_form"] == "ttc":
        return (abs(dv) if active else 0.0) / max(gap, math.sqrt(costs["v_small"]))
    return (dv * dv if active else 0.0) + 1.0 / (gap * gap + costs["v_small"])


def _terms(comfort, efficiency, safety, costs):
    return (
        costs["w_comfort"] * comfort / costs["n_comfort"]
        + costs["w_efficiency"] * efficiency / costs["n_efficiency"]
        + costs["w_safety"] * safety / costs["n_safety"]
    )


def _first_step(rule: str, offset: float, k_start: int, lc: list, steps: int) -> int:
    """The first step of an insertion rule (K+1: never), one candidate's motion `lc` step by step."""
    if rule == "t0":
        return 0
    if rule == "t_start":
        return k_start
    return next((k for k in range(steps + 1) if abs(lc[k][1]) >= offset), steps + 1)


def evaluate_scalar(state: PlanningState, decision, settings: dict) -> tuple[float, float, list[float]]:
    """(J_LC, J_TF, constraints) of one decision [wait, duration, v_end, distance_offset]."""
    wait, duration, v_end, offset = (float(d) for d in decision)
    dt, steps, d_end = state.dt, state.steps, state.end_y
    y0, vy0, ay0 = (float(q) for q in state.lateral)
    costs, limits = settings["costs"], settings["constraints"]
    k_start = round(wait / dt)
    k_end = k_start + round(duration / dt)
    s1 = state.stage1
    x0, v0, a0 = float(s1.x[k_start]), float(s1.v[k_start]), float(s1.a[k_start])
    distance = duration * (v0 + v_end) / 2 + duration**2 * a0 / 12 + offset
    cx, cy = _quintic(x0, v0, a0, x0 + distance, v_end, 0.0, duration), _quintic(y0, vy0, ay0, d_end, 0, 0, duration)
    # AV_LC, per step: x, y, vx, vy, ax, ay, jx, jy
    lc = []
    for k in range(steps + 1):
        if k < k_start:
            lc.append((s1.x[k], y0, s1.v[k], 0.0, s1.a[k], 0.0, s1.jerk[k], 0.0))
        elif k <= k_end:
            tau = min((k - k_start) * dt, duration)
            x, y = _poly(cx, tau, 0), _poly(cy, tau, 0)
            lc.append(
                (
                    x,
                    y,
                    _poly(cx, tau, 1),
                    _poly(cy, tau, 1),
                    _poly(cx, tau, 2),
                    _poly(cy, tau, 2),
                    _poly(cx, tau, 3),
                    _poly(cy, tau, 3),
                )
            )
        else:
            after = (k - k_end) * dt
            lc.append((_poly(cx, duration, 0) + v_end * after, d_end, v_end, 0.0, 0.0, 0.0, 0.0, 0.0))
    # insertion steps: the followers', and AV_LC's own switch to the gap's leader
    k_insert = _first_step(state.insertion_rule, state.insertion_offset, k_start, lc, steps)
    k_own_leader = _first_step(state.own_leader_rule, state.own_leader_offset, k_start, lc, steps)
    lead = state.leader
    # the vehicles in the gap at step k: its leader, the commitments that joined it, AV_LC once inserted
    joining = [c for c in state.committed if c.joins_gap]

    def in_gap(k):
        found = [(lead.x[k], lead.v[k], lead.a[k], state.leader_length)]
        found += [(c.x[k], c.v[k], c.a[k], c.length) for c in joining if k >= c.k_insert]
        return found

    virtual = []
    for k in range(steps + 1):
        found = in_gap(k) + ([(lc[k][0], lc[k][2], lc[k][4], 0.0)] if k >= k_insert else [])
        virtual.append(min(found, key=lambda q: q[0])[:3])  # the rearmost: the first follower's leader
    # followers
    f0 = state.followers
    x = [float(q) for q in f0.x]
    v = [float(q) for q in f0.v]
    a = [float(q) for q in f0.a]
    m = len(x) - 1
    # histories from before t0, behind the vehicle ahead of the gap; then the virtual leader
    platoon = ScalarPlatoon(x, v, a, state.follower_params, list(range(-1, m)), dt)
    platoon.x[0], platoon.v[0], platoon.a[0] = virtual[0]
    fx, fv, fa, fj = [list(platoon.x[1:])], [list(platoon.v[1:])], [], []
    for k in range(steps):
        external = [virtual[k][2]] + [0.0] * m
        platoon.step(external)
        fa.append(list(platoon.a[1:]))
        fj.append(list(platoon.jerk[1:]))
        platoon.x[0], platoon.v[0], platoon.a[0] = virtual[k + 1]
        fx.append(list(platoon.x[1:]))
        fv.append(list(platoon.v[1:]))
    fa.append(fa[-1])
    fj.append(fj[-1])
    # costs
    window = range(steps + 1) if settings["cost_horizon"] == "fixed" else range(k_end + 1)
    j_lc = 0.0
    j_tf = 0.0
    params = state.follower_params
    for k in window:
        x_k, _, vx, vy, _, _, jx, jy = lc[k]
        in_stage2 = k_start <= k <= k_end
        jerk = math.hypot(jx, jy) if in_stage2 else abs(jx)
        if k >= k_own_leader:  # the nearest in the gap ahead of AV_LC (the gap's leader when none is)
            ahead = [q for q in in_gap(k) if q[0] > x_k] or in_gap(k)[:1]
            lx, lv, _, ll = min(ahead, key=lambda q: q[0])
        else:
            lx, lv, ll = state.stage1_leader_x[k], state.stage1_leader_v[k], state.stage1_leader_length
        gap = lx - ll - x_k
        j_lc += (
            _terms(
                jerk,
                abs(math.hypot(vx, vy) - state.av_lc_desired_speed),
                _safety(vx, lv, gap if math.isfinite(gap) else math.inf, costs),
                costs,
            )
            * dt
        )
        for i in range(m):
            ahead_x = virtual[k][0] if i == 0 else fx[k][i - 1]
            ahead_v = virtual[k][1] if i == 0 else fv[k][i - 1]
            net = ahead_x - fx[k][i] - params.length[i]
            term = _terms(
                abs(fj[k][i]),
                abs(fv[k][i] - params.desired_speed[i + 1]),
                _safety(fv[k][i], ahead_v, net, costs),
                costs,
            )
            j_tf += state.follower_weights[i] * term * dt
    # constraints
    g = [-math.inf] * 4
    for k in range(k_start, k_end + 1):
        _, _, vx, vy, ax, ay, jx, jy = lc[k]
        speed = math.hypot(vx, vy)
        g[0] = max(g[0], limits["v_min"] - speed)
        g[1] = max(g[1], speed - limits["v_max"])
        g[2] = max(g[2], math.hypot(ax, ay) - limits["a_max"])
        g[3] = max(g[3], math.hypot(jx, jy) - limits["j_max"])
    g += [limits["distance_min"] - distance, distance - limits["distance_max"]]
    scale, points, margin = limits["ellipse_scale"], limits["ellipse_points"], limits["safety_margin"]

    def lc_ellipse(k):
        x_k, y_k, vx, vy = lc[k][:4]
        h = math.atan2(vy, vx)
        L = state.av_lc_length
        return (
            x_k - 0.5 * L * math.cos(h),
            y_k - 0.5 * L * math.sin(h),
            h,
            scale * L / 2,
            scale * state.av_lc_width / 2,
        )

    def other(x_front, y, length, width):
        return (x_front - 0.5 * length, y, 0.0, scale * length / 2, scale * width / 2)

    far = margin + FAR  # as in evaluation: the bound stands in only where the margin holds anyway
    worst_leader = worst_follower = worst_obstacle = -math.inf
    for k in range(steps + 1):
        e = lc_ellipse(k)
        worst_leader = max(
            worst_leader,
            margin
            - _ellipse_gap(e, other(lead.x[k], state.lane_width, state.leader_length, state.leader_width), points, far),
        )
        worst_follower = max(
            worst_follower,
            margin - _ellipse_gap(e, other(fx[k][0], state.lane_width, params.length[1], params.width[1]), points, far),
        )
        for j in range(len(state.obstacle_x)):
            worst_obstacle = max(
                worst_obstacle,
                margin
                - _ellipse_gap(
                    e, other(state.obstacle_x[j], 0.0, state.obstacle_length[j], state.obstacle_width[j]), points, far
                ),
            )
    g += [worst_leader, worst_follower, worst_obstacle]
    worst_spacing = -math.inf
    for k in range(steps + 1):
        for i in range(m):
            ahead_x = virtual[k][0] if i == 0 else fx[k][i - 1]
            worst_spacing = max(worst_spacing, params.length[i] - (ahead_x - fx[k][i]))
    g.append(worst_spacing)
    # the followers' braking over the horizon (every step's applied acceleration)
    # each against the limit or the braking it would apply without the lane change
    limit = [max(limits["follower_decel_max"], state.follower_decel_undisturbed[i]) for i in range(m)]
    g.append(max(max(-fa[k][i] for k in range(steps)) - limit[i] for i in range(m)))
    worst_committed = -math.inf
    for c in state.committed:
        for k in range(steps + 1):
            h, half = float(c.heading[k]), 0.5 * c.length
            them = (c.x[k] - half * math.cos(h), c.y[k] - half * math.sin(h), h, scale * half, scale * c.width / 2)
            worst_committed = max(worst_committed, margin - _ellipse_gap(lc_ellipse(k), them, points, far))
    g.append(worst_committed)
    return j_lc, j_tf, g
