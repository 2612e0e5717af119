"""Report plots (matplotlib, Agg backend): the front (Fig. 9a), trajectories (Fig. 9b-d), AV_LC and costs (Fig. 10)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
from rsu_planner.quintic import evaluate as polyval
from vehicle_sim.plots import pyplot, save_figure
from vehicle_sim.scenario import ROLE_AV, ROLE_AV_LC, ROLE_HV

COLOURS = {ROLE_AV: "tab:blue", ROLE_HV: "k", ROLE_AV_LC: "tab:red"}


def front_plot(
    front: np.ndarray,
    selected: tuple[float, float] | None,
    baseline: tuple[float, float] | None,
    out: Path,
    title: str,
    exhaustive: np.ndarray | None = None,
) -> Path:
    """Front points (J_LC, J_TF), the tangent circle through the selected point, selected and leftmost."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    if exhaustive is not None and len(exhaustive):
        ax.plot(exhaustive[:, 0], exhaustive[:, 1], "s", color="0.7", ms=4, label="exhaustive grid front")
    ax.plot(front[:, 0], front[:, 1], "o", color="tab:blue", ms=5, label="NSGA-II front")
    if selected is not None:
        r = float(np.hypot(*selected))
        arc = np.linspace(0, np.pi / 2, 200)
        ax.plot(r * np.cos(arc), r * np.sin(arc), "--", color="tab:red", label=f"tangent circle r = {r:.2f}")
        ax.plot(*selected, "*", color="tab:red", ms=14, label="selected (min norm)")
        ax.set_xlim(0, max(front[:, 0].max(), r) * 1.05)
        ax.set_ylim(0, max(front[:, 1].max(), r) * 1.05)
    if baseline is not None:
        ax.plot(*baseline, "D", color="k", ms=8, label="baseline (leftmost)")
    ax.set_xlabel("J_LC (cost of AV_LC)")
    ax.set_ylabel("J_TF (cost of the target-lane followers)")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    return save_figure(fig, out, dpi=120)


EVENT_STYLE = {  # marker, colour, label of safety.run_safety's marks on the speed panel
    "hard": ("v", "tab:orange", "hard braking"),
    "emergency": ("X", "tab:red", "emergency braking"),
    "collision": ("*", "m", "collision"),
}


def trajectories_plot(log, out: Path, title: str, marks=()) -> Path:
    """Position, speed and time headway of the target lane and AV_LC over time (Fig. 9b-d);
    `marks` [kind, vehicle id, t] (safety.run_safety) are drawn on the speed traces."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    movers = [j for j in range(len(log.ids)) if log.roles[j] in COLOURS]
    order = sorted(movers, key=lambda j: -log.x_front[-1, j])  # every vehicle exists at the end
    for j in order:
        colour = COLOURS[log.roles[j]]
        width = 2.0 if log.roles[j] == ROLE_AV_LC else 0.8
        axes[0].plot(log.t, log.x_front[:, j], color=colour, lw=width)
        axes[1].plot(log.t, log.v[:, j], color=colour, lw=width)
    target = [j for j in order if log.roles[j] != ROLE_AV_LC]
    for ahead, behind in itertools.pairwise(target):
        headway = (log.x_front[:, ahead] - log.x_front[:, behind]) / np.maximum(log.v[:, behind], 0.1)
        axes[2].plot(log.t, headway, color=COLOURS[log.roles[behind]], lw=0.8)
    axes[0].set(ylabel="position (m)", title=title)
    axes[1].set(ylabel="speed (m/s)")
    axes[2].set(ylabel="time headway to the vehicle ahead (s)", xlabel="time (s)", ylim=(0, 8))
    for ax in axes:
        ax.grid(True, alpha=0.3)
    for kind in EVENT_STYLE:
        points = [(t, log.v[np.argmin(np.abs(log.t - t)), log.column(v)]) for k, v, t in marks if k == kind]
        if points:
            marker, colour, label = EVENT_STYLE[kind]
            axes[1].plot(*zip(*points, strict=True), marker, color=colour, ms=9, ls="", label=label)
    if marks:
        axes[1].legend(fontsize=8)
    axes[0].plot([], [], color="tab:red", label="AV_LC")
    axes[0].plot([], [], color="tab:blue", label="AV (ACC, or IDM in paper mode)")
    axes[0].plot([], [], color="k", label="HV (LCM)")
    axes[0].legend(fontsize=8)
    return save_figure(fig, out)


PLAN_SAMPLES = 61  # points of the planned quintic drawn over the lane change


def av_lc_plot(log, costs, out: Path, title: str) -> Path:
    """AV_LC's lateral and longitudinal motion, and each vehicle's cost per step (Fig. 10).

    With a plan in `log.plan` (t_start, duration, x_coeffs, y_coeffs) its lateral position
    and speed are drawn over the recorded ones.
    """
    plt = pyplot()
    i = log.column(0)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    axes[0, 0].plot(log.t, log.y_front[:, i], "r", label="recorded")
    axes[0, 1].plot(log.t, log.v[:, i], "r", label="speed (recorded)")
    plan = log.plan
    if plan is not None and plan.status == 0:
        tau = np.linspace(0, plan.duration, PLAN_SAMPLES)
        x_coeffs, y_coeffs = np.array(plan.x_coeffs), np.array(plan.y_coeffs)
        speed = np.hypot(polyval(x_coeffs, tau, 1), polyval(y_coeffs, tau, 1))
        axes[0, 0].plot(plan.t_start + tau, polyval(y_coeffs, tau), "k--", label="plan")
        axes[0, 1].plot(plan.t_start + tau, speed, "k--", label="plan")
    axes[0, 0].set(ylabel="lateral y (m)", title="AV_LC lateral")
    axes[0, 1].set(ylabel="longitudinal speed (m/s)", title="AV_LC longitudinal")
    total_lc = costs.per_step_lc.sum(axis=-1)
    axes[1, 0].plot(costs.t, total_lc, "r", label="AV_LC")
    for rank, vehicle_id in enumerate(costs.follower_ids):
        axes[1, 0].plot(costs.t, costs.per_step_tf[:, rank].sum(axis=-1), label=f"vehicle {vehicle_id}")
    axes[1, 0].set(ylabel="cost per second", xlabel="time (s)", title="total cost per vehicle")
    names = ("comfort", "efficiency", "safety")
    for term in range(3):
        axes[1, 1].plot(costs.t, costs.per_step_tf[:, 0, term], label=f"vehicle {costs.follower_ids[0]} {names[term]}")
    axes[1, 1].set(xlabel="time (s)", title=f"cost terms of vehicle {costs.follower_ids[0]}")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    return save_figure(fig, out)
