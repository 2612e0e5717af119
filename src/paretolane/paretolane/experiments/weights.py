"""`paretolane experiment weights`: the §V.B plan over the simplex of the unstated cost weights.

The paper gives the normalisers of eq. 19-20 but not w_comfort, w_efficiency, w_safety.
This experiment plans the default scenario for every weight triple on a grid of the
simplex (w_comfort + w_efficiency + w_safety = 1; the reduction in % does not change with
a common scale of the weights, nor with the paper's plain sum instead of our Σ·dt) and
records what the paper reports: the reduction of total cost of the selected plan over the
leftmost one, the execution point (wait), duration and final speed, and the ratio
J_TF / J_LC of the selected point (scale-free: the paper's is 34.00 / 14.11 = 2.41).
It answers whether some choice of weights reproduces the paper's plan (docs/REPRODUCTION.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from vehicle_sim.plots import pyplot, save_figure

from paretolane.experiments.common import PAPER_V_B, cell_inputs, run_cells, safety_summary, write_csv

FULL_STEP = 0.1  # grid step on the simplex: 66 weight triples
QUICK_STEP = 0.5  # 6 triples (the test suite)
PAPER_RATIO = PAPER_V_B["j_tf"] / PAPER_V_B["j_lc"]
PAPER_WAIT = PAPER_V_B["t_start"] - 300.0  # s after t0 = 300 s
PAPER_DURATION = PAPER_V_B["t_end"] - PAPER_V_B["t_start"]
NEAR_REDUCTION = 2.0  # percentage points around the paper's 12.22 % that count as "near"


def simplex_grid(step: float) -> list[tuple[float, float, float]]:
    """Weight triples (comfort, efficiency, safety) >= 0 summing to 1, on a grid of `step`."""
    n = round(1.0 / step)
    if not math.isclose(n * step, 1.0):
        raise ValueError(f"the simplex step must divide 1, got {step}")
    return [(i / n, j / n, (n - i - j) / n) for i in range(n + 1) for j in range(n + 1 - i)]


HEADER = (
    "w_comfort",
    "w_efficiency",
    "w_safety",
    "status",
    "sel_j_lc",
    "sel_j_tf",
    "base_j_lc",
    "base_j_tf",
    "reduction_percent",
    "wait_s",
    "duration_s",
    "v_end_m_s",
    "j_tf_over_j_lc",
)
WAITS = 0.5  # s: a selected plan "waits" from this wait on (the paper's is 0.6 s)
LONG = PAPER_DURATION - 0.5  # s: a duration this long counts as near the paper's 6 s
NEAR_LISTED = 6  # triples named in the findings line


def _row(weights: tuple[float, float, float], cell: dict) -> dict:
    """One CSV row (HEADER's keys) from a planned cell; NaN where the cell has no plan."""
    row = dict.fromkeys(HEADER, np.nan)
    row.update(w_comfort=weights[0], w_efficiency=weights[1], w_safety=weights[2], status=cell["status"])
    if "selected" in cell:
        (sel_lc, sel_tf), (base_lc, base_tf) = cell["selected"], cell["baseline"]
        wait, duration, v_end, _ = cell["selected_decisions"]
        row.update(
            status="OK",
            sel_j_lc=sel_lc,
            sel_j_tf=sel_tf,
            base_j_lc=base_lc,
            base_j_tf=base_tf,
            reduction_percent=cell["improvement"],
            wait_s=wait,
            duration_s=duration,
            v_end_m_s=v_end,
            j_tf_over_j_lc=sel_tf / sel_lc if sel_lc > 0 else np.inf,
        )
    return row


def weights_experiment(args, inputs, out: Path) -> int:
    """Plan the default scenario for every weight triple of the grid; table, findings and plot."""
    grid = simplex_grid(QUICK_STEP if args.quick else FULL_STEP)
    cells = [
        (
            f"w = ({c:.1f}, {e:.1f}, {s:.1f})",
            cell_inputs(args, [f"costs.w_comfort={c}", f"costs.w_efficiency={e}", f"costs.w_safety={s}"]),
        )
        for c, e, s in grid
    ]
    print(f"[weights] {len(cells)} weight triples on the simplex", flush=True)
    results = run_cells(args, cells)
    rows = [_row(weights, cell) for weights, (_, cell) in zip(grid, results, strict=True)]
    write_csv(out / "weights.csv", list(HEADER), [[row[key] for key in HEADER] for row in rows])
    lines = _summary(rows) + safety_summary([cell for _, cell in results])
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    _plot(rows, out / "weights.png")
    print("\n".join(lines))
    return 0


def _weights(r: dict) -> str:
    return f"({r['w_comfort']:.1f}, {r['w_efficiency']:.1f}, {r['w_safety']:.1f})"


def _summary(rows: list[dict]) -> list[str]:
    ok = [r for r in rows if r["status"] == "OK"]
    lines = [
        "# §V.B over the cost weights (w_comfort, w_efficiency, w_safety)",
        "",
        f"Paper: reduction {PAPER_V_B['reduction_percent']} %, wait {PAPER_WAIT:.1f} s, duration "
        f"{PAPER_DURATION:.1f} s, v_end {PAPER_V_B['v_end']:g} m/s, J_TF / J_LC {PAPER_RATIO:.2f}.",
        "",
    ]
    if not ok:
        return [*lines, "No weight triple gave a feasible plan."]
    reduction = np.array([r["reduction_percent"] for r in ok])
    best = ok[int(np.argmax(reduction))]
    near = [r for r in ok if abs(r["reduction_percent"] - PAPER_V_B["reduction_percent"]) <= NEAR_REDUCTION]
    named = "; ".join(f"{_weights(r)}: wait {r['wait_s']:.1f} s, {r['duration_s']:.1f} s" for r in near[:NEAR_LISTED])
    more = " …" if len(near) > NEAR_LISTED else ""
    lines += [
        f"- {len(ok)} of {len(rows)} triples feasible; reduction over the simplex "
        f"{reduction.min():.2f} .. {reduction.max():.2f} % (median {np.median(reduction):.2f} %).",
        f"- Largest reduction {best['reduction_percent']:.2f} % at w = {_weights(best)}: wait {best['wait_s']:.1f} s, "
        f"duration {best['duration_s']:.1f} s, v_end {best['v_end_m_s']:.1f} m/s, "
        f"J_TF / J_LC {best['j_tf_over_j_lc']:.2f}.",
        f"- Within {NEAR_REDUCTION:g} points of the paper's reduction: {len(near)} triples"
        + (f" ({named}{more})." if near else "."),
        f"- Selected plans that wait >= {WAITS:g} s before starting: {sum(r['wait_s'] >= WAITS for r in ok)}; "
        f"with a duration >= {LONG:.1f} s: {sum(r['duration_s'] >= LONG for r in ok)}.",
        "",
        "| w_comfort | w_efficiency | w_safety | reduction % | wait (s) | duration (s) | v_end (m/s) | J_TF / J_LC |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        weights = f"| {r['w_comfort']:.1f} | {r['w_efficiency']:.1f} | {r['w_safety']:.1f} |"
        if r["status"] != "OK":
            lines.append(f"{weights} {r['status']} | | | | |")
            continue
        lines.append(
            f"{weights} {r['reduction_percent']:.2f} | {r['wait_s']:.1f} | {r['duration_s']:.1f} | "
            f"{r['v_end_m_s']:.1f} | {r['j_tf_over_j_lc']:.2f} |"
        )
    return lines


def _plot(rows: list[dict], out: Path) -> None:
    """Two triangles of the simplex, coloured by the reduction and by the selected duration."""
    plt = pyplot()
    columns = ("w_comfort", "w_efficiency", "w_safety", "reduction_percent", "duration_s")
    ok = np.array([[r[key] for key in columns] for r in rows if r["status"] == "OK"], float)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, math.sqrt(3) / 2], [0.0, 0.0]])
    labels = (("comfort", (-0.05, -0.06)), ("efficiency", (0.95, -0.06)), ("safety", (0.45, 0.9)))
    for ax, column, title, cmap in (
        (axes[0], 3, "reduction of total cost (%)", "viridis"),
        (axes[1], 4, "selected duration (s)", "plasma"),
    ):
        ax.plot(corners[:, 0], corners[:, 1], color="k", linewidth=0.8)
        if len(ok):
            # barycentric (comfort, efficiency, safety) to the plane: each weight pulls towards its corner
            px = ok[:, 1] + 0.5 * ok[:, 2]
            py = ok[:, 2] * math.sqrt(3) / 2
            points = ax.scatter(px, py, c=ok[:, column], cmap=cmap, s=110, edgecolors="k", linewidths=0.3)
            fig.colorbar(points, ax=ax, label=title)
        for name, (x, y) in labels:
            ax.annotate(f"w_{name} = 1", (x, y), fontsize=9)
        ax.set_title(title)
        ax.set_aspect("equal")
        ax.axis("off")
    fig.suptitle(
        f"§V.B over the cost weights (paper: {PAPER_V_B['reduction_percent']} %, duration {PAPER_DURATION:.1f} s)"
    )
    save_figure(fig, out)
