"""Reference vs actual plots of a tracking run (matplotlib, Agg: files only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from vehicle_sim.plots import pyplot, save_figure

from mpc_tracker.tracking import TrackingLog


def plot_tracking(log: TrackingLog, out: Path, title: str = "LTV-MPC tracking") -> Path:
    """x-y path, lateral position, heading, steering and acceleration: reference vs actual."""
    plt = pyplot()
    fig, axes = plt.subplots(5, 1, figsize=(8, 11), sharex=False)
    ref, act = log.reference, log.state
    axes[0].plot(ref[:, 0], ref[:, 1], "k--", label="reference")
    axes[0].plot(act[:, 0], act[:, 1], "r", label="actual")
    axes[0].set(xlabel="x (m)", ylabel="y (m)", title=title)
    axes[0].legend()
    axes[1].plot(log.t, ref[:, 1], "k--", log.t, act[:, 1], "r")
    axes[1].set(ylabel="lateral y (m)")
    axes[2].plot(log.t, np.degrees(ref[:, 2]), "k--", log.t, np.degrees(act[:, 2]), "r")
    axes[2].set(ylabel="heading (deg)")
    axes[3].plot(log.t, np.degrees(log.reference_input[:, 1]), "k--", log.t, np.degrees(log.command[:, 1]), "r")
    axes[3].set(ylabel="steering (deg)")
    axes[4].plot(log.t, log.reference_input[:, 0], "k--", log.t, log.command[:, 0], "r")
    axes[4].set(ylabel="acceleration (m/s^2)", xlabel="time (s)")
    for ax in axes[1:]:
        ax.grid(True, alpha=0.3)
    return save_figure(fig, out)
