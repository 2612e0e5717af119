"""§V.D Table 2: AV time headway x minimum spacing, both algorithms (Fig. 12-13)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from vehicle_sim.plots import pyplot, save_figure

from paretolane.experiments.common import (
    cell_inputs,
    run_cells,
    safety_summary,
    write_csv,
)


def table2_experiment(args, inputs, out: Path) -> int:
    """§V.D Table 2: AV time headway T x minimum spacing s1, both algorithms."""
    headways = [1.0, 2.5] if args.quick else [1.0, 1.5, 2.0, 2.5]
    spacings = [7.0, 15.0] if args.quick else [7.0, 9.0, 11.0, 13.0, 15.0]
    # long headways settle slowly from the uniform start: every cell decides at 600 s instead of 300 s
    settle = ["lane_change.t0=600", "duration=900"]
    cells = [
        ((T, s1), cell_inputs(args, [*settle, f"av.time_headway={T}", f"av.s1={s1}"]))
        for T in headways
        for s1 in spacings
    ]
    results = run_cells(args, cells)
    rows = []
    for (T, s1), cell in results:
        sel, base = cell.get("selected", [np.nan] * 2), cell.get("baseline", [np.nan] * 2)
        total_s, total_b = sum(sel), sum(base)
        rows.append(
            [
                T,
                s1,
                cell.get("headway_av", np.nan),
                *base,
                total_b,
                *sel,
                total_s,
                100 * (total_b - total_s) / total_b if total_b else np.nan,
                cell["status"],
            ]
        )
    write_csv(
        out / "table2.csv",
        [
            "T_s",
            "s1_m",
            "av_headway_s",
            "existing_lc",
            "existing_surrounding",
            "existing_total",
            "proposed_lc",
            "proposed_surrounding",
            "proposed_total",
            "improvement_percent",
            "status",
        ],
        rows,
    )
    lines = [
        "# Table 2 (paper §V.D): AV desired time headway x minimum spacing",
        "",
        "| T | s1 | time headway | existing LC | existing surr. | existing total | proposed LC | proposed surr. "
        "| proposed total | improvement |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r[0]:g} s | {r[1]:g} m | {r[2]:.2f} s | {r[3]:.2f} | {r[4]:.2f} | {r[5]:.2f} | {r[6]:.2f} "
            f"| {r[7]:.2f} | {r[8]:.2f} | {r[9]:.2f} % |"
        )
    improved = all(r[8] <= r[5] + 1e-9 for r in rows if r[10] == "OK")

    def rises(column: int) -> bool:
        return all(np.all(np.diff([r[column] for r in rows if r[0] == T and r[10] == "OK"]) > 0) for T in headways)

    rises_with_t = all(
        np.all(np.diff([r[column] for r in rows if r[1] == s1 and r[10] == "OK"]) > 0)
        for s1 in spacings
        for column in (5, 8)
    )
    lines += [
        "",
        f"Selected total <= baseline total in every cell: {'yes' if improved else 'no'}.",
        f"Total cost rises with s1 at every T: existing {'yes' if rises(5) else 'no'}, "
        f"proposed {'yes' if rises(8) else 'no'}; rises with T at every s1 (both): {'yes' if rises_with_t else 'no'}.",
        *safety_summary([cell for _, cell in results]),
        "",
    ]
    (out / "summary.md").write_text("\n".join(lines))
    _table2_plots(rows, headways, out)
    print("\n".join(lines))
    return 0


def _table2_plots(rows, headways, out: Path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for T in headways:
        mine = [r for r in rows if r[0] == T]
        axes[0].plot([r[1] for r in mine], [r[2] for r in mine], "o-", label=f"T = {T:g} s")
        axes[1].plot([r[1] for r in mine], [r[8] for r in mine], "o-", label=f"proposed, T = {T:g} s")
        axes[1].plot(
            [r[1] for r in mine],
            [r[5] for r in mine],
            "x--",
            color=axes[1].lines[-1].get_color(),
            label=f"existing, T = {T:g} s",
        )
    axes[0].set(xlabel="s1 (m)", ylabel="AV time headway (s)", title="Fig. 12: AV time headway")
    axes[1].set(xlabel="s1 (m)", ylabel="total cost", title="Fig. 13: total cost")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    save_figure(fig, out / "fig12_13.png")
