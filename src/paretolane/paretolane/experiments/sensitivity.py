"""§V.D Fig. 14: fronts over AV_LC's initial speed and distance to the follower."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError
from vehicle_sim.plots import pyplot, save_figure

from paretolane.experiments.common import (
    cell_inputs,
    run_cells,
    safety_summary,
    write_csv,
    write_summary,
)


def sensitivity_experiment(args, inputs, out: Path) -> int:
    """§V.D Fig. 14: fronts and selected costs over AV_LC's initial speed and distance to the follower."""
    speeds = [18.0, 25.0] if args.quick else [18.0, 19.0, 20.0, 21.0, 22.0, 23.0, 24.0, 25.0]
    distances = [20.0, 40.0] if args.quick else [10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0]
    wanted = [("speed", v, f"lane_change.speed={v}") for v in speeds]
    wanted += [("distance", d, f"lane_change.distance_to_follower={d}") for d in distances]
    cells = []
    for parameter, value, override in wanted:
        try:
            cells.append((f"{parameter} = {value:g}", cell_inputs(args, [override])))
        except ConfigError as error:
            print(f"  {parameter} = {value:g}: rejected ({error})", flush=True)
    results = [(label.split(" = ")[0], float(label.split(" = ")[1]), cell) for label, cell in run_cells(args, cells)]
    rows = []
    for parameter, value, cell in results:
        sel, base = cell.get("selected", [np.nan] * 2), cell.get("baseline", [np.nan] * 2)
        rows.append(
            [parameter, value, cell["status"], *sel, sum(sel), *base, sum(base), cell.get("improvement", np.nan)]
        )
    write_csv(
        out / "sensitivity.csv",
        [
            "parameter",
            "value",
            "status",
            "sel_j_lc",
            "sel_j_tf",
            "sel_total",
            "base_j_lc",
            "base_j_tf",
            "base_total",
            "improvement_percent",
        ],
        rows,
    )
    _overlay(results, out)
    lines = [
        "# Sensitivity of the front (paper §V.D, Fig. 14)",
        "",
        "| parameter | value | selected J_LC | selected J_TF | total | leftmost total | reduction % |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]:g} | {r[3]:.2f} | {r[4]:.2f} | {r[5]:.2f} | {r[8]:.2f} | {r[9]:.2f} |")
    lines += safety_summary([cell for _, _, cell in results])
    write_summary(out, "\n".join(lines) + "\n")
    return 0


def _overlay(results, out: Path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    for ax, parameter, unit in ((axes[0], "speed", "m/s"), (axes[1], "distance", "m")):
        cells = [(v, c) for p, v, c in results if p == parameter and c.get("front")]
        colours = plt.cm.viridis(np.linspace(0, 1, max(len(cells), 2)))
        for (value, cell), colour in zip(cells, colours, strict=False):
            front = np.array(cell["front"])
            ax.plot(front[:, 0], front[:, 1], "o-", ms=3, color=colour, label=f"{value:g} {unit}")
            if "selected" in cell:
                ax.plot(*cell["selected"], "*", ms=12, color=colour)
        ax.set(xlabel="J_LC", ylabel="J_TF", title=f"front vs AV_LC's initial {parameter} (stars: selected)")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    save_figure(fig, out / "fronts.png")
