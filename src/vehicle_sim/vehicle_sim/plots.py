"""Plots of simulated traffic (matplotlib, Agg backend: files only, no screen needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def pyplot():
    """matplotlib.pyplot on the Agg backend (files only, no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out: Path | str, dpi: int = 110) -> Path:
    """Lay the figure out, write it to `out` (creating its folder) and close it."""
    plt = pyplot()
    out = Path(out)
    if not fig.get_constrained_layout():
        fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def _speed_lines(ax, t: np.ndarray, x: np.ndarray, v: np.ndarray, limits=None):
    """Each vehicle's trajectory (columns of x, v over t) on `ax`, coloured by its speed."""
    from matplotlib.collections import LineCollection

    segments, speeds = [], []
    for j in range(x.shape[1]):
        points = np.column_stack([t, x[:, j]])
        segments.append(np.stack([points[:-1], points[1:]], axis=1))
        speeds.append(0.5 * (v[:-1, j] + v[1:, j]))
    lines = LineCollection(np.concatenate(segments), cmap="jet_r", linewidths=1.2)
    lines.set_array(np.concatenate(speeds))
    if limits is not None:
        lines.set_clim(*limits)
    ax.add_collection(lines)
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(np.nanmin(x), np.nanmax(x))
    ax.set_xlabel("time (s)")
    return lines


def speed_heatmap(
    t: np.ndarray,
    x: np.ndarray,
    v: np.ndarray,
    out: Path,
    highlight: int | None = None,
    title: str = "Longitudinal speed, time-space",
    rectangle=None,
) -> Path:
    """Time-space diagram: each vehicle's trajectory coloured by its speed (paper Fig. 11).

    t (k,), x and v (k, n). `highlight` (a column, e.g. AV_LC) is drawn as a red line;
    `rectangle` ((x0, x1), (t0, t1)) draws Edie's area A.
    """
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(9, 5.5))
    lines = _speed_lines(ax, t, x, v)
    if highlight is not None:
        ax.plot(t, x[:, highlight], color="red", linewidth=2.0, label="AV_LC")
        ax.legend(loc="upper left")
    if rectangle is not None:
        (x0, x1), (t0, t1) = rectangle
        ax.add_patch(plt.Rectangle((t0, x0), t1 - t0, x1 - x0, fill=False, edgecolor="blue", linewidth=1.5))
    ax.set_ylabel("longitudinal position (m)")
    ax.set_title(title)
    fig.colorbar(lines, ax=ax, label="speed (m/s)")
    return save_figure(fig, out, dpi=120)


def speed_heatmaps(panels, out: Path, title: str) -> Path:
    """Several time-space diagrams side by side on one speed scale: `panels` of (name, t, x, v)."""
    plt = pyplot()
    fig, axes = plt.subplots(
        1, len(panels), figsize=(4.2 * len(panels) + 1.0, 5.0), sharey=True, squeeze=False, layout="constrained"
    )
    top = max(float(np.nanmax(v)) for _, _, _, v in panels)
    for ax, (name, t, x, v) in zip(axes[0], panels, strict=True):
        lines = _speed_lines(ax, t, x, v, limits=(0.0, top))
        ax.set_title(name)
    axes[0][0].set_ylabel("longitudinal position (m)")
    fig.suptitle(title)
    fig.colorbar(lines, ax=list(axes[0]), label="speed (m/s)")
    return save_figure(fig, out, dpi=110)
