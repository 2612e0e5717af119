"""`paretolane experiment workzone`: the RSU serving every AV at a work-zone bottleneck, on SUMO.

Per cell (demand x AV share) and arm (`sumo`: AVs merge by SUMO's lane-change model;
`leftmost`, `pareto`: by the plan-once RSU service with the baseline's or the paper's
selection; paretolane.offline.workzone_run), over seeds: the discharge rate downstream of the closure,
travel time and delay per vehicle, stops, every vehicle's minimum TTC, collisions, the RSU's
requests and answers (OK, INFEASIBLE, INVALID_INPUT), plans driven to their end, given up and
fallbacks, and its plan latency. CSV, markdown, a summary plot and the time-space speed heatmap
of the open lane (Fig. 11's layout) per arm and cell (first seed) under runs/experiments/workzone/.
Each run is kept in cases/ as it ends (experiments.case_store): a rerun computes only what is missing.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
from vehicle_sim.plots import pyplot, save_figure, speed_heatmap

from paretolane.experiments.case_store import CaseStore, task_key
from paretolane.experiments.common import QUICK_SOLVER, write_csv, write_summary
from paretolane.experiments.executors import run_tasks
from paretolane.offline.workzone_run import ARMS

DEMANDS, PENETRATIONS, SEEDS = (1200.0, 1800.0), (0.5,), 1
QUICK = {"demand": (1200.0,), "penetration": (0.5,), "seeds": 1}
QUICK_OVERRIDES = ["simulation.duration=240.0", "simulation.warmup=60.0"]
FIGURES = (
    ("discharge_veh_h", "discharge (veh/h)", "{:.0f}"),
    ("travel_time_s", "travel time (s)", "{:.1f}"),
    ("delay_s", "delay (s/veh)", "{:.1f}"),
    ("stops_per_vehicle", "stops/veh", "{:.2f}"),
    ("min_ttc_p5_s", "min TTC p5 (s)", "{:.2f}"),
    ("ttc_critical_share", "TTC < 1.5 s (share of vehicles)", "{:.3f}"),
    ("collisions", "collisions", "{:.0f}"),
    ("rsu_requests", "RSU requests", "{:.0f}"),
    ("rsu_ok", "OK", "{:.0f}"),
    ("rsu_infeasible", "INFEASIBLE", "{:.0f}"),
    ("rsu_invalid", "INVALID_INPUT", "{:.0f}"),
    ("rsu_merged", "merged on plan", "{:.0f}"),
    ("rsu_cancelled", "plans given up", "{:.0f}"),
    ("rsu_fallbacks", "fallbacks to SUMO", "{:.0f}"),
    ("plan_p50_ms", "plan p50 (ms)", "{:.0f}"),
    ("plan_p90_ms", "plan p90 (ms)", "{:.0f}"),
)


def run_case(task: dict) -> dict:
    """One arm of one cell with one seed (a process of its own may run it: libsumo runs one per process)."""
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.workzone_scenario import load_workzone

    from paretolane.offline.workzone_run import run_workzone

    config = load_workzone(task["file"], task["overrides"])
    result = run_workzone(
        config, load_drivers(), task["arm"], task["seed"], samples=task["samples"], planner_overrides=task["planner"]
    )
    return {**result, "id": task["id"], "demand": task["demand"], "penetration": task["penetration"],
            "seed": task["seed"]}  # fmt: skip


def tasks_of(args) -> list[dict]:
    quick = args.quick
    demands = QUICK["demand"] if quick else (args.demand or DEMANDS)
    shares = QUICK["penetration"] if quick else (args.penetration or PENETRATIONS)
    seeds = QUICK["seeds"] if quick else (args.seeds or SEEDS)
    overrides = [*(QUICK_OVERRIDES if quick else []), *args.workzone_set]
    if args.lanes:
        overrides.append(f"road.lanes={args.lanes}")
    tasks = []
    for demand in demands:
        for share in shares:
            for seed in range(1, seeds + 1):
                for arm in ARMS:
                    cell = [f"demand.flow={demand!r}", f"demand.av_share={share!r}"]
                    tasks.append({
                        "id": f"{arm}-{demand:g}-{share:g}-s{seed}", "arm": arm, "demand": demand, "penetration": share,
                        "seed": seed, "file": args.workzone, "overrides": [*overrides, *cell], "samples": seed == 1,
                        "planner": list(QUICK_SOLVER) if quick else [],
                    })  # fmt: skip
    return tasks


def workzone_experiment(args, inputs, out: Path) -> int:
    """Every task, then the tables and plots (identical for any --jobs and executor)."""
    from vehicle_sim.workzone_scenario import load_workzone

    load_workzone(args.workzone, [*(QUICK_OVERRIDES if args.quick else []), *args.workzone_set])  # errors first
    tasks = tasks_of(args)
    for task in tasks:
        task["key"] = task_key(task)
    cases = CaseStore(out, "workzone")
    done = {task["id"]: stored for task in tasks if (stored := cases.load(task)) is not None}
    todo = [task for task in tasks if task["id"] not in done]
    print(f"[workzone] {len(tasks)} runs ({len(ARMS)} arms; {len(done)} already in {cases.folder}), "
          f"executor {args.executor}, {args.jobs} worker(s)")  # fmt: skip

    def store(task: dict, result: dict) -> None:  # as each run ends (its heatmap drawn): a kill loses only what runs
        samples = result.pop("samples")
        if samples:
            heatmap(samples, result, out)
        done[task["id"]] = cases.store(task, result)

    started = time.monotonic()
    run_tasks(run_case, todo, args.executor, args.jobs, args.address,
              lambda task, result: f"{task['id']}: {result['discharge_veh_h']:.0f} veh/h", store)  # fmt: skip
    print(f"[workzone] {len(todo)} runs in {time.monotonic() - started:.1f} s")
    results = [done[task["id"]] for task in tasks]
    names = ["id", "arm", "demand", "penetration", "seed", "vehicles", "completed", *(key for key, _, _ in FIGURES)]
    write_csv(out / "runs.csv", names, [[result[name] for name in names] for result in results])
    (out / "reasons.json").write_text(json.dumps({r["id"]: r["reasons"] for r in results}, indent=1))
    rows = cell_means(results)
    summary_plot(rows, out)
    write_summary(out, summary(rows, args))
    return 0


def cell_means(results: list[dict]) -> list[dict]:
    """Per (demand, penetration, arm): the mean of each figure over the seeds."""
    rows = []
    keys = sorted({(r["demand"], r["penetration"]) for r in results})
    for demand, share in keys:
        for arm in ARMS:
            runs = [r for r in results if (r["demand"], r["penetration"], r["arm"]) == (demand, share, arm)]
            row = {"demand": demand, "penetration": share, "arm": arm, "seeds": len(runs)}
            for key, _, _ in FIGURES:
                values = [r[key] for r in runs if r[key] is not None and not math.isnan(r[key])]
                row[key] = float(np.mean(values)) if values else math.nan
            rows.append(row)
    return rows


def summary(rows: list[dict], args) -> str:
    head = "| demand (veh/h) | AV share | arm | " + " | ".join(label for _, label, _ in FIGURES) + " |"
    lines = [
        "# Work-zone bottleneck on SUMO: who merges the AVs",
        "",
        "Arms: `sumo` = SUMO's lane-change model; `leftmost` / `pareto` = the plan-once RSU (baseline /",
        "tangent-circle selection). Means over the seeds; RSU figures are per run. docs/WORKZONE.md reads them.",
        "",
        head,
        "|" + "---|" * (3 + len(FIGURES)),
    ]
    for row in rows:
        cells = [fmt.format(row[key]) if not math.isnan(row[key]) else "-" for key, _, fmt in FIGURES]
        lines.append(f"| {row['demand']:g} | {row['penetration']:g} | {row['arm']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def heatmap(samples: list, result: dict, out: Path) -> None:
    """The open lane's time-space speed diagram of one run (paper Fig. 11's layout)."""
    open_lane = [s for s in samples if s[4] == 1]
    if not open_lane:
        return
    times = np.unique([s[0] for s in open_lane])
    ids = np.unique([s[1] for s in open_lane])
    row, col = {t: k for k, t in enumerate(times)}, {v: k for k, v in enumerate(ids)}
    x, v = np.full((times.size, ids.size), np.nan), np.full((times.size, ids.size), np.nan)
    for t, vid, xk, vk, _ in open_lane:
        x[row[t], col[vid]], v[row[t], col[vid]] = xk, vk
    name = f"heatmap_{result['demand']:g}_{result['penetration']:g}_{result['arm']}.png"
    title = f"open lane, {result['demand']:g} veh/h, AV share {result['penetration']:g}: {result['arm']}"
    speed_heatmap(times, x, v, out / name, title=title)


def summary_plot(rows: list[dict], out: Path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    cells = sorted({(r["demand"], r["penetration"]) for r in rows})
    labels = [f"{d:g} veh/h\nAV {p:g}" for d, p in cells]
    width = 0.8 / len(ARMS)
    for ax, (key, label, _) in zip(axes, (FIGURES[0], FIGURES[2], FIGURES[4]), strict=True):
        for k, arm in enumerate(ARMS):
            values = [
                next(r[key] for r in rows if (r["demand"], r["penetration"], r["arm"]) == (*c, arm)) for c in cells
            ]
            ax.bar(np.arange(len(cells)) + (k - 1) * width, values, width, label=arm)
        ax.set_xticks(np.arange(len(cells)), labels)
        ax.set_title(label)
    axes[0].legend()
    save_figure(fig, out / "summary.png")
