"""`paretolane experiment workzone`: the RSU serving every AV at a work-zone bottleneck, on SUMO.

Per cell (demand x AV share) and arm (paretolane.offline.workzone_run: `sumo`, `human`,
`sumo-zipper`, `leftmost`, `pareto`), over seeds paired across the arms (each seed's arrivals
are the same in every arm): the discharge rate downstream of the closure, travel time and delay
per vehicle, stops, CO2 and fuel, every vehicle's minimum TTC, collisions, the RSU's requests
and answers, plans driven to their end, given up and fallbacks, and its plan latency. Per AV
share and seed the capacity reference C1 (saturated demand on the zone's open lanes, no
closure); each arm's capacity drop against it (the `human` arm's against C1 of HVs alone).
Summary: means with Student-t 95 % intervals over the seeds and each arm's paired difference to
`sumo` with its interval; CSV, markdown, a summary plot and per cell the open lane's time-space
speed diagrams of every arm side by side (first seed) under runs/experiments/workzone/. Each
run is kept in cases/ as it ends (experiments.case_store): a rerun computes only what is
missing.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError
from vehicle_sim.plots import pyplot, save_figure, speed_heatmaps

from paretolane.config.workzone_rsu import RULES
from paretolane.experiments.case_store import CaseStore, task_key
from paretolane.experiments.common import QUICK_SOLVER, write_csv, write_summary
from paretolane.experiments.executors import run_tasks
from paretolane.experiments.intervals import paired_t_interval, t_interval
from paretolane.offline.workzone_run import ARMS, CAPACITY, braking_against_prediction

DEMANDS, PENETRATIONS, SEEDS = (1200.0, 1800.0, 2400.0), (0.5,), 5
# the default campaign's arms; with --arms all also the plan-once RSU arms (leftmost, pareto: 4-5x slower) and
# cooperative-fifo (the merge order's comparison)
DEFAULT_ARMS = ("sumo", "sumo-zipper", "human", "cooperative")
QUICK = {"demand": (1200.0,), "penetration": (0.5,), "seeds": 1}
QUICK_OVERRIDES = ["simulation.duration=240.0", "simulation.warmup=60.0"]
FIGURES = (
    ("discharge_veh_h", "discharge (veh/h)", "{:.0f}"),
    ("entered_veh_h", "entered (veh/h)", "{:.0f}"),
    ("travel_time_s", "travel time (s)", "{:.1f}"),
    ("delay_s", "delay (s/veh)", "{:.1f}"),
    ("stops_per_vehicle", "stops/veh", "{:.2f}"),
    ("co2_g_per_vehicle", "CO2 (g/veh)", "{:.0f}"),
    ("fuel_g_per_vehicle", "fuel (g/veh)", "{:.0f}"),
    ("hardest_braking_ms2", "hardest braking (m/s^2)", "{:.2f}"),
    ("min_ttc_p5_s", "min TTC p5 (s)", "{:.2f}"),
    ("ttc_critical_share", "TTC < 1.5 s (share of vehicles)", "{:.3f}"),
    ("collisions", "collisions per run", "{:.2f}"),  # (a mean: one in three seeds is 0.33, never rounded away)
    ("rsu_requests", "RSU requests", "{:.0f}"),
    ("rsu_ok", "OK", "{:.0f}"),
    ("rsu_infeasible", "INFEASIBLE", "{:.0f}"),
    ("rsu_invalid", "INVALID_INPUT", "{:.0f}"),
    ("rsu_merged", "merged on plan", "{:.0f}"),
    ("rsu_cancelled", "plans given up", "{:.0f}"),
    ("rsu_fallbacks", "fallbacks to SUMO", "{:.0f}"),
    ("rsu_held", "held for a later batch (zipper)", "{:.0f}"),
    ("plan_p50_ms", "plan p50 (ms)", "{:.0f}"),
    ("plan_p90_ms", "plan p90 (ms)", "{:.0f}"),
    ("braking_pairs", "(plan, follower) pairs", "{:.0f}"),
    ("braking_excess_mean_ms2", "follower braking beyond predicted: mean (m/s^2)", "{:.2f}"),
    ("braking_excess_p95_ms2", "p95 (m/s^2)", "{:.2f}"),
    ("braking_beyond_1ms2_share", "share > 1 m/s^2 beyond", "{:.3f}"),
)
# the RSU arms' figures of predicted against realised follower braking (workzone_run.braking_against_prediction)
PREDICTION_FIGURES = ("braking_pairs", "braking_excess_mean_ms2", "braking_excess_p95_ms2", "braking_beyond_1ms2_share")
# the figures reported with intervals and as paired differences to `sumo`
HEADLINE = ("discharge_veh_h", "entered_veh_h", "delay_s", "stops_per_vehicle", "co2_g_per_vehicle", "min_ttc_p5_s",
            "ttc_critical_share", "collisions")  # fmt: skip
LABELS = {key: (label, fmt) for key, label, fmt in FIGURES}
REFERENCE_ARM = "sumo"
ORDER_PAIR = ("cooperative", "cooperative-fifo")  # zipper against FIFO merge sequencing, paired by seed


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


def arms_of(args) -> tuple[str, ...]:
    """The arms asked for (--arms; `all`; default DEFAULT_ARMS, --quick every arm), in ARMS' order;
    `sumo` always (the paired reference); none with --capacity."""
    if args.capacity:
        return ()
    unknown = set(args.arms or ()) - {*ARMS, "all"}
    if unknown:
        raise ConfigError(f"--arms: {', '.join(sorted(unknown))} unknown; allowed {', '.join(ARMS)} or all")
    asked = set(ARMS if args.quick or args.arms == ["all"] else (args.arms or DEFAULT_ARMS))
    return tuple(arm for arm in ARMS if arm in asked or arm == REFERENCE_ARM)


def tasks_of(args) -> list[dict]:
    quick = args.quick
    demands = QUICK["demand"] if quick else (args.demand or DEMANDS)
    shares = QUICK["penetration"] if quick else (args.penetration or PENETRATIONS)
    seeds = QUICK["seeds"] if quick else (args.seeds or SEEDS)
    overrides = [*(QUICK_OVERRIDES if quick else []), *args.workzone_set]
    if args.lanes:
        overrides.append(f"road.lanes={args.lanes}")
    planner = list(QUICK_SOLVER) if quick else []
    tasks = []

    def add(arm: str, demand: float, share: float, seed: int, cell: list[str]) -> None:
        tasks.append({
            "id": f"{arm}-{demand:g}-{share:g}-s{seed}", "arm": arm, "demand": demand, "penetration": share,
            "seed": seed, "file": args.workzone, "overrides": [*overrides, *cell],
            "samples": seed == 1 and arm != CAPACITY, "planner": planner,
        })  # fmt: skip

    capacity_shares = sorted({*shares, *((0.0,) if "human" in arms_of(args) or args.capacity else ())})
    for share in capacity_shares:  # C1: per share and seed (no demand of its own); `human`'s is share 0's
        for seed in range(1, seeds + 1):
            add(CAPACITY, 0.0, share, seed, [f"demand.av_share={share!r}"])
    for demand in demands:
        for share in shares:
            for seed in range(1, seeds + 1):
                for arm in arms_of(args):
                    add(arm, demand, share, seed, [f"demand.flow={demand!r}", f"demand.av_share={share!r}"])
    return tasks


def workzone_experiment(args, inputs, out: Path) -> int:
    """Every task, then the tables and plots (identical for any --jobs and executor)."""
    from vehicle_sim.workzone_scenario import load_workzone

    load_workzone(args.workzone, [*(QUICK_OVERRIDES if args.quick else []), *args.workzone_set])  # errors first
    tasks = tasks_of(args)
    for task in tasks:
        task["key"] = task_key(task)
    names = ["id", "arm", "demand", "penetration", "seed", "vehicles", "completed", *(key for key, _, _ in FIGURES)]
    stored = tuple(n for n in (*names, "reasons", "blocked") if n not in PREDICTION_FIGURES)
    cases = CaseStore(out, "workzone", fields=stored)
    done, todo = cases.split(tasks, lambda task: stored_case(cases, task))
    arms = arms_of(args)
    print(f"[workzone] {len(tasks)} runs ({len(arms)} arms and the capacity reference; {len(done)} already in "
          f"{cases.folder}), executor {args.executor}, {args.jobs} worker(s)")  # fmt: skip
    samples_dir = out / "samples"
    samples_dir.mkdir(parents=True, exist_ok=True)

    def store(task: dict, result: dict) -> None:  # as each run ends: a kill loses only what runs
        samples = result.pop("samples")
        if samples:
            save_open_lane(samples, samples_dir / f"{task['id']}.npz")
        done[task["id"]] = cases.store(task, result)

    crashed: dict[str, str] = {}

    def crash(task: dict, cause: str) -> None:  # SUMO died in it: recorded, the campaign goes on
        crashed[task["id"]] = cause
        print(f"[workzone] {task['id']}: its process {cause}; left out, a rerun runs it again", flush=True)

    started = time.monotonic()
    run_tasks(run_case, todo, args.executor, args.jobs, args.address,
              lambda task, result: f"{task['id']}: {result['discharge_veh_h']:.0f} veh/h", store,
              fresh_process=True, on_crash=crash)  # fmt: skip
    print(f"[workzone] {len(todo)} runs in {time.monotonic() - started:.1f} s")
    results = [done[task["id"]] for task in tasks if task["id"] in done]
    write_csv(out / "runs.csv", names, [[result[name] for name in names] for result in results])
    (out / "reasons.json").write_text(json.dumps({r["id"]: r["reasons"] for r in results}, indent=1))
    runs = [r for r in results if r["arm"] != CAPACITY]
    capacity = capacity_rows([r for r in results if r["arm"] == CAPACITY])
    rows = cell_stats(runs, arms, capacity)
    if rows:
        summary_plot(rows, arms, out)
        for demand, share in sorted({(r["demand"], r["penetration"]) for r in rows}):
            heatmap_panels(samples_dir, arms, demand, share, out)
    write_summary(out, summary(rows, capacity, arms) + blocked_summary(runs) + crashed_summary(crashed))
    return 1 if crashed else 0


def blocked_summary(runs: list[dict]) -> str:
    """The cooperative arms' given-up plans by what SUMO's lane-change model said blocked them at the
    end (summed over the seeds), a markdown section; empty without any."""
    totals: dict[tuple, dict[str, int]] = {}
    for run in runs:
        for cause, count in (run.get("blocked") or {}).items():
            cell = totals.setdefault((run["demand"], run["penetration"], run["arm"]), {})
            cell[cause] = cell.get(cause, 0) + count
    if not totals:
        return ""
    lines = ["", "## Given-up plans by what blocked SUMO's lane change at the end (its LCA_* state; all seeds)", "",
             "| demand (veh/h) | AV share | arm | causes |", "|---|---|---|---|"]  # fmt: skip
    for (demand, share, arm), causes in sorted(totals.items()):
        text = ", ".join(f"{cause} {count}" for cause, count in sorted(causes.items(), key=lambda item: -item[1]))
        lines.append(f"| {demand:g} | {share:g} | {arm} | {text} |")
    return "\n".join(lines) + "\n"


def crashed_summary(crashed: dict[str, str]) -> str:
    """The runs whose process died (a crash in SUMO's native code), a markdown section; empty without any."""
    if not crashed:
        return ""
    lines = ["", "## Runs that crashed (left out of every figure and pair above; a rerun runs them again)", "",
             "| run | how its process ended |", "|---|---|"]  # fmt: skip
    lines += [f"| {run} | {cause} |" for run, cause in sorted(crashed.items())]
    return "\n".join(lines) + "\n"


def stored_case(cases: CaseStore, task: dict) -> dict | None:
    """The stored result of `task`; one stored before the prediction figures had none: an arm
    without an RSU gets them empty, an RSU arm runs again (said in one line)."""
    stored = cases.load(task)
    if stored is None or all(key in stored for key in PREDICTION_FIGURES):
        return stored
    if task["arm"] in RULES:
        print(f"[workzone] {task['id']}: stored without the predicted follower braking; it runs again", flush=True)
        return None
    return {**stored, **braking_against_prediction([])}


def capacity_rows(results: list[dict]) -> dict[float, dict]:
    """Per AV share: C1's mean and 95 % interval over the seeds, and each seed's value (by seed)."""
    out = {}
    for share in sorted({r["penetration"] for r in results}):
        runs = {r["seed"]: r["discharge_veh_h"] for r in results if r["penetration"] == share}
        values = list(runs.values())
        out[share] = {"mean": float(np.mean(values)), "ci": t_interval(values), "seeds": len(values), "by_seed": runs}
    return out


def cell_stats(results: list[dict], arms, capacity: dict) -> list[dict]:
    """Per (demand, penetration, arm): each figure's mean over the seeds; for the headline figures
    its 95 % interval and the paired difference to `sumo` (same seeds) with its interval; the
    capacity drop 1 - discharge / C1 (paired by seed)."""
    rows = []
    for demand, share in sorted({(r["demand"], r["penetration"]) for r in results}):
        cell = [r for r in results if (r["demand"], r["penetration"]) == (demand, share)]
        by_arm = {arm: {r["seed"]: r for r in cell if r["arm"] == arm} for arm in arms}
        reference = by_arm[REFERENCE_ARM]
        for arm in arms:
            runs = by_arm[arm]
            row = {"demand": demand, "penetration": share, "arm": arm, "seeds": len(runs)}
            for key, _, _ in FIGURES:
                values = _finite(r[key] for r in runs.values())
                row[key] = float(np.mean(values)) if values else math.nan
            for key in HEADLINE:
                row[f"{key}_ci"] = t_interval(_finite(r[key] for r in runs.values()))
                row[f"{key}_diff"] = _paired(runs, reference, key)
                if arm == ORDER_PAIR[0] and by_arm.get(ORDER_PAIR[1]):
                    row[f"{key}_diff_order"] = _paired(runs, by_arm[ORDER_PAIR[1]], key)
            c1 = capacity.get(0.0 if arm == "human" else share, {}).get("by_seed", {})
            drops = [1.0 - runs[s]["discharge_veh_h"] / c1[s] for s in sorted(runs) if s in c1]
            row["capacity_drop"] = float(np.mean(drops)) if drops else math.nan
            row["capacity_drop_ci"] = t_interval(drops)
            rows.append(row)
    return rows


def _paired(runs: dict, reference: dict, key: str) -> tuple[float, float, float]:
    """The mean paired difference of `key` between two arms' runs (by seed) and its 95 % interval."""
    pairs = [(runs[s][key], reference[s][key]) for s in sorted(set(runs) & set(reference))]
    pairs = [(a, b) for a, b in pairs if math.isfinite(a) and math.isfinite(b)]
    return paired_t_interval([a for a, _ in pairs], [b for _, b in pairs])


def _finite(values) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(v)]


def _with_interval(mean: float, interval: tuple[float, float], fmt: str) -> str:
    if math.isnan(mean):
        return "-"
    if math.isnan(interval[0]):
        return fmt.format(mean)
    return f"{fmt.format(mean)} [{fmt.format(interval[0])}, {fmt.format(interval[1])}]"


def summary(rows: list[dict], capacity: dict, arms) -> str:
    lines = [
        "# Work-zone bottleneck on SUMO: who merges the AVs",
        "",
        "Arms: `sumo` = SUMO's lane-change model; `sumo-zipper` = the same, lane 0 ending at SUMO's zipper",
        "junction; `human` = the same arrivals, every vehicle an HV (its capacity drop against C1 at share 0);",
        "`leftmost` / `pareto` = the plan-once RSU (baseline / tangent-circle selection); `cooperative` =",
        "the RSU as shipped (zipper merge order), `cooperative-fifo` = the same with every pending request",
        "planned at once (first come, first served). Seeds are",
        "paired across the arms (the same arrivals). Means over the seeds with Student-t 95 %",
        "intervals in brackets (none with one seed). docs/WORKZONE.md reads them.",
        "",
        "## Capacity reference C1 (the zone's open lanes, no closure, saturated demand)",
        "",
        "| AV share | seeds | C1 (veh/h) |",
        "|---|---|---|",
    ]
    for share, c in capacity.items():
        lines.append(f"| {share:g} | {c['seeds']} | {_with_interval(c['mean'], c['ci'], '{:.0f}')} |")
    head = ["demand (veh/h)", "AV share", "arm", "seeds", *(LABELS[k][0] for k in HEADLINE), "capacity drop vs C1"]
    lines += ["", "## Headline figures", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [_with_interval(row[k], row[f"{k}_ci"], LABELS[k][1]) for k in HEADLINE]
        drop = _with_interval(row["capacity_drop"], row["capacity_drop_ci"], "{:.3f}")
        lines.append(f"| {row['demand']:g} | {row['penetration']:g} | {row['arm']} | {row['seeds']} | "
                     + " | ".join(cells) + f" | {drop} |")  # fmt: skip
    head = ["demand (veh/h)", "AV share", "arm", *(LABELS[k][0] for k in HEADLINE)]
    lines += [
        "",
        f"## Paired difference to `{REFERENCE_ARM}` (arm minus `{REFERENCE_ARM}`, same seeds; 95 % interval)",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for row in (r for r in rows if r["arm"] != REFERENCE_ARM):
        cells = [_with_interval(row[f"{k}_diff"][0], row[f"{k}_diff"][1:], LABELS[k][1]) for k in HEADLINE]
        lines.append(f"| {row['demand']:g} | {row['penetration']:g} | {row['arm']} | " + " | ".join(cells) + " |")
    ordered = [r for r in rows if f"{HEADLINE[0]}_diff_order" in r]
    if ordered:
        head = ["demand (veh/h)", "AV share", *(LABELS[k][0] for k in HEADLINE)]
        lines += ["", f"## Merge order: `{ORDER_PAIR[0]}` (zipper) minus `{ORDER_PAIR[1]}` (same seeds; 95 % interval)",
                  "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]  # fmt: skip
        for row in ordered:
            cells = [_with_interval(row[f"{k}_diff_order"][0], row[f"{k}_diff_order"][1:], LABELS[k][1])
                     for k in HEADLINE]  # fmt: skip
            lines.append(f"| {row['demand']:g} | {row['penetration']:g} | " + " | ".join(cells) + " |")
    head = ["demand (veh/h)", "AV share", "arm", *(label for key, label, _ in FIGURES if key not in HEADLINE)]
    lines += [
        "",
        "## Every figure (means over the seeds)",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for row in rows:
        cells = [fmt.format(row[key]) if not math.isnan(row[key]) else "-" for key, _, fmt in FIGURES
                 if key not in HEADLINE]  # fmt: skip
        lines.append(f"| {row['demand']:g} | {row['penetration']:g} | {row['arm']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def save_open_lane(samples: list, path: Path) -> None:
    """The open lane's samples of one run (time, vehicle number, x, speed), for its time-space diagram."""
    open_lane = np.array([s[:4] for s in samples if s[4] == 1], float).reshape(-1, 4)
    np.savez_compressed(path, samples=open_lane)


def heatmap_panels(samples_dir: Path, arms, demand: float, share: float, out: Path) -> Path | None:
    """The open lane's time-space speed diagrams of every arm of one cell, side by side (Fig. 11's
    layout, one colour scale), from the first seed's samples; None without them."""
    panels = []
    for arm in arms:
        path = samples_dir / f"{arm}-{demand:g}-{share:g}-s1.npz"
        if not path.exists():
            continue
        samples = np.load(path)["samples"]
        if not samples.size:
            continue
        times, t_index = np.unique(samples[:, 0], return_inverse=True)
        ids, v_index = np.unique(samples[:, 1], return_inverse=True)
        x, v = np.full((times.size, ids.size), np.nan), np.full((times.size, ids.size), np.nan)
        x[t_index, v_index], v[t_index, v_index] = samples[:, 2], samples[:, 3]
        panels.append((arm, times, x, v))
    if not panels:
        return None
    name = f"heatmap_{demand:g}_{share:g}.png"
    return speed_heatmaps(panels, out / name, title=f"open lane, {demand:g} veh/h, AV share {share:g} (seed 1)")


def summary_plot(rows: list[dict], arms, out: Path) -> None:
    """Discharge, delay and min-TTC p5 per cell and arm, with the 95 % intervals as error bars."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    cells = sorted({(r["demand"], r["penetration"]) for r in rows})
    labels = [f"{d:g} veh/h\nAV {p:g}" for d, p in cells]
    width = 0.8 / len(arms)
    for ax, key in zip(axes, ("discharge_veh_h", "delay_s", "min_ttc_p5_s"), strict=True):
        for k, arm in enumerate(arms):
            picked = [next(r for r in rows if (r["demand"], r["penetration"], r["arm"]) == (*c, arm)) for c in cells]
            means = np.array([r[key] for r in picked])
            low = np.array([r[f"{key}_ci"][0] for r in picked])
            high = np.array([r[f"{key}_ci"][1] for r in picked])
            errors = np.where(np.isnan(low), 0.0, [means - low, high - means])
            ax.bar(np.arange(len(cells)) + (k - 0.5 * (len(arms) - 1)) * width, means, width, yerr=errors,
                   capsize=2, label=arm)  # fmt: skip
        ax.set_xticks(np.arange(len(cells)), labels)
        ax.set_title(LABELS[key][0])
    axes[0].legend()
    save_figure(fig, out / "summary.png")
