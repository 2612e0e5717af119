"""`paretolane experiment scenario | sensitivity | macro | table2 | random | weights`, offline.

The paper's §V.B, §V.D (Fig. 14, Table 2) and §V.C, randomly drawn scenarios, and the §V.B
plan over the cost weights the paper does not state (weights_experiment.py).

Each experiment calls the cores (no ROS graph), is deterministic, prints progress, and
writes CSV + markdown + PNG under runs/experiments/<name>/ with a metadata.json recording
the parameters, seed, package versions and git revision. --jobs N runs independent cells
in parallel processes (results identical for any N); --quick is the reduced version the
test suite runs.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from importlib import metadata
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from rsu_planner.planner import plan
from rsu_planner.quintic import evaluate as polyval
from rsu_planner.state import planning_state
from rsu_planner.trajectory import lane_change_motion
from vehicle_sim.config_io import ConfigError
from vehicle_sim.plots import pyplot, save_figure
from vehicle_sim.run import run_scene
from vehicle_sim.scenario import TARGET_LANE, WarmupError, build_scene

from paretolane.inputs import add_input_arguments, inputs_from_args, split_overrides
from paretolane.modes import DEFAULT_MODE
from paretolane.options import at_least
from paretolane.plots import av_lc_plot, front_plot, trajectories_plot
from paretolane.runlog import RunLog, realised_costs
from paretolane.safety import run_safety, safety_line

QUICK_SOLVER = ["solver.population=20", "solver.generations=6"]
PAPER_V_B = {
    "radius": 36.81,
    "j_lc": 14.11,
    "j_tf": 34.00,
    "total": 48.11,
    "reduction_percent": 12.22,
    "t_start": 300.6,
    "t_end": 306.6,
    "v_end": 26.0,
    "peak_lateral_speed": 1.1,
}


def provenance(args: argparse.Namespace, inputs) -> dict:
    root = Path(__file__).resolve()
    try:
        revision = (
            subprocess.run(
                ["git", "rev-parse", "HEAD"], cwd=root.parent, capture_output=True, text=True, timeout=10
            ).stdout.strip()
            or "unknown"
        )
    except OSError:
        revision = "unknown"
    versions = {name: metadata.version(name) for name in ("numpy", "scipy", "pymoo", "osqp", "matplotlib")}
    return {
        "command": sys.argv,
        "git_revision": revision,
        "versions": versions,
        "quick": args.quick,
        "jobs": args.jobs,
        "scenario": inputs.scenario,
        "drivers": inputs.drivers,
        "planner": inputs.planner,
    }


def offline_run(inputs, choice, state, scene) -> RunLog:
    """The scene run to t0 + horizon with AV_LC on a chosen plan's quintic, as a RunLog for the
    plots and the safety figures."""
    follow, t_start, motion = _prescribed(state, choice)
    duration = choice.decisions[1]
    xc, yc = motion.x_coeffs[0], motion.y_coeffs[0]
    run = run_scene(scene, inputs.scenario, t_end=state.t0 + state.steps * state.dt, motion=follow, t_start=t_start)
    y = np.where(scene.lanes == TARGET_LANE, inputs.scenario["lane_change"]["lane_width"], 0.0)[None, :].repeat(
        len(run.t), 0
    )
    y[:, scene.av_lc] = run.y_av_lc
    lanes = scene.lanes[None, :].repeat(len(run.t), 0)
    plan_info = SimpleNamespace(
        status=0,
        t_start=t_start,
        t_end=t_start + duration,
        duration=duration,
        x_coeffs=list(xc),
        y_coeffs=list(yc),
        t0=state.t0,
    )
    return RunLog(
        run.t,
        run.t,
        scene.ids.copy(),
        scene.roles.copy(),
        lanes,
        run.x,
        y,
        np.zeros_like(run.x),
        run.v,
        run.a,
        run.jerk,
        scene.params.length.copy(),
        plan=plan_info,
    )


def plan_safety(inputs, result, state, scene) -> dict:
    """run_safety of the selected and the baseline plan, each run offline with AV_LC on its quintic."""
    return {
        name: run_safety(offline_run(inputs, choice, state, scene), inputs.drivers, state.t0)
        for name, choice in (("selected", result.selected), ("baseline", result.baseline))
    }


def plan_cell(inputs) -> dict:
    """One planning cell: scene, plan, and the figures the experiments tabulate (picklable)."""
    scene = build_scene(inputs.scenario, inputs.drivers)
    state = planning_state(scene, inputs.scenario, inputs.planner)
    result = plan(state, inputs.planner)
    out = {
        "status": result.status,
        "reason": result.reason,
        "front": result.front_objectives.tolist(),
        "front_decisions": result.front_decisions.tolist(),
        "wall_time": result.wall_time,
        "headway_av": scene.warmup.mean_headway_av,
        "headway_hv": scene.warmup.mean_headway_hv,
    }
    if result.selected is not None:
        out.update(
            selected=[result.selected.j_lc, result.selected.j_tf],
            baseline=[result.baseline.j_lc, result.baseline.j_tf],
            selected_decisions=result.selected.decisions.tolist(),
            baseline_decisions=result.baseline.decisions.tolist(),
            improvement=100 * result.improvement,
            safety=plan_safety(inputs, result, state, scene),
        )
    return out


def safety_summary(cells: list[dict]) -> list[str]:
    """Markdown lines: over every planned cell, the strongest follower braking and the event
    counts, for the selected and the baseline plans (each run offline on its quintic)."""
    lines = ["", "Safety, each plan run offline with AV_LC on its quintic (every target-lane follower):", ""]
    for name in ("selected", "baseline"):
        runs = [cell["safety"][name] for cell in cells if "safety" in cell]
        if not runs:
            continue
        worst = min(r["min_follower_accel_m_s2"] for r in runs)
        counts = [
            sum(r[key] for r in runs) for key in ("hard_braking_events", "emergency_braking_events", "collisions")
        ]
        lines.append(
            f"- {name}: strongest follower braking {worst:.2f} m/s^2 over {len(runs)} cells; hard braking events "
            f"{counts[0]}, emergency braking events {counts[1]}, collisions {counts[2]}"
        )
    return lines


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)


def scenario_experiment(args, inputs, out: Path) -> int:
    """§V.B: the front, tangent circle, selected vs leftmost, trajectories and costs (Fig. 9-10)."""
    started = time.monotonic()
    scene = build_scene(inputs.scenario, inputs.drivers)
    state = planning_state(scene, inputs.scenario, inputs.planner)
    print(f"[scenario] {scene.warmup.summary()}", flush=True)
    result = plan(state, inputs.planner)
    if result.selected is None:
        print(f"[scenario] {result.status}: {result.reason}", file=sys.stderr)
        return 1
    sel, base = result.selected, result.baseline
    radius = sel.norm
    motion = lane_change_motion(state, sel.decisions[None, :])
    peak_lateral = float(np.max(np.abs(motion.vy[0])))
    write_csv(
        out / "front.csv",
        ["wait_s", "duration_s", "v_end_m_s", "distance_offset_m", "j_lc", "j_tf"],
        [[*d, *f] for d, f in zip(result.front_decisions.tolist(), result.front_objectives.tolist(), strict=True)],
    )
    front_plot(
        result.front_objectives,
        (sel.j_lc, sel.j_tf),
        (base.j_lc, base.j_tf),
        out / "front.png",
        f"{inputs.scenario['name']}: Pareto front (Fig. 9a)",
    )
    log = offline_run(inputs, sel, state, scene)
    safety = plan_safety(inputs, result, state, scene)
    desired = {int(v): float(scene.params.desired_speed[j]) for j, v in enumerate(scene.ids)}
    horizon = state.steps * state.dt
    costs = realised_costs(
        log, inputs.planner, inputs.drivers["av"]["desired_speed"], desired, state.t0, state.t0 + horizon
    )
    trajectories_plot(
        log,
        out / "trajectories.png",
        f"{inputs.scenario['name']}: selected plan (Fig. 9b-d, {args.mode} mode)",
        safety["selected"]["marks"],
    )
    av_lc_plot(log, costs, out / "av_lc.png", "AV_LC and every vehicle's cost (Fig. 10)")
    ours = {
        "radius": radius,
        "j_lc": sel.j_lc,
        "j_tf": sel.j_tf,
        "total": sel.total,
        "reduction_percent": 100 * result.improvement,
        "t_start": state.t0 + sel.decisions[0],
        "t_end": state.t0 + sel.decisions[0] + sel.decisions[1],
        "v_end": sel.decisions[2],
        "peak_lateral_speed": peak_lateral,
    }
    summary = {
        "ours": ours,
        "paper": PAPER_V_B,
        "baseline": {"j_lc": base.j_lc, "j_tf": base.j_tf, "total": base.total, "decisions": base.decisions.tolist()},
        "selected_decisions": sel.decisions.tolist(),
        "planner_wall_time_s": result.wall_time,
        "mode": args.mode,
        "safety": safety,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    lines = ["# Scenario study (paper §V.B)", "", "| quantity | ours | paper |", "|---|---|---|"]
    for key, label in (
        ("radius", "tangent circle radius"),
        ("j_lc", "J_LC selected"),
        ("j_tf", "J_TF selected"),
        ("total", "total selected"),
        ("reduction_percent", "reduction vs leftmost (%)"),
        ("t_start", "t_start (s)"),
        ("t_end", "t_end (s)"),
        ("v_end", "final speed (m/s)"),
        ("peak_lateral_speed", "peak lateral speed (m/s)"),
    ):
        lines.append(f"| {label} | {ours[key]:.2f} | {PAPER_V_B[key]:.2f} |")
    lines += [
        "",
        f"Baseline (leftmost): J_LC {base.j_lc:.2f}, J_TF {base.j_tf:.2f}, total {base.total:.2f}.",
        "Costs are sums times dt (seconds), a tenth of the paper's plain sums; see docs/PLANNER.md.",
        "",
        f"Mode {args.mode}. Safety (offline run on each plan's quintic):",
        f"- selected: {safety_line(safety['selected'])}",
        f"- baseline: {safety_line(safety['baseline'])}",
        "",
    ]
    (out / "summary.md").write_text("\n".join(lines))
    print("\n".join(lines))
    print(f"[scenario] done in {time.monotonic() - started:.1f} s")
    return 0


def sensitivity_experiment(args, inputs, out: Path) -> int:
    """§V.D Fig. 14: fronts and selected costs over AV_LC's initial speed and distance to the follower."""
    speeds = [18.0, 25.0] if args.quick else [18.0, 19.0, 20.0, 21.0, 22.0, 23.0, 24.0, 25.0]
    distances = [20.0, 40.0] if args.quick else [10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0]
    wanted = [("speed", v, f"lane_change.speed={v}") for v in speeds]
    wanted += [("distance", d, f"lane_change.distance_to_follower={d}") for d in distances]
    cells = []
    for parameter, value, override in wanted:
        try:
            cells.append((f"{parameter} = {value:g}", _cell_inputs(args, [override])))
        except ConfigError as error:
            print(f"  {parameter} = {value:g}: rejected ({error})", flush=True)
    results = [(label.split(" = ")[0], float(label.split(" = ")[1]), cell) for label, cell in _run_cells(args, cells)]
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
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


class _Serial:
    """ProcessPoolExecutor's interface, run in this process (--jobs 1)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, function, *args):
        return SimpleNamespace(result=lambda: function(*args))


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


def _prescribed(state, choice):
    """AV_LC's motion t -> (x, y, v, a) for a chosen plan (the quintic, then lane keeping at v_end, as
    the planner predicts), its t_start, and the plan's Motion."""
    motion = lane_change_motion(state, choice.decisions[None, :])
    xc, yc = motion.x_coeffs[0], motion.y_coeffs[0]
    t_start, duration, v_end = state.t0 + choice.decisions[0], choice.decisions[1], choice.decisions[2]

    def at(c, tau, d=0) -> float:
        return float(np.ravel(polyval(c, tau, d))[0])

    def follow(t):
        tau = min(max(t - t_start, 0.0), duration)
        after = max(t - t_start - duration, 0.0)
        if after > 0:
            return at(xc, tau) + v_end * after, at(yc, tau), v_end, 0.0
        return at(xc, tau), at(yc, tau), at(xc, tau, 1), at(xc, tau, 2)

    return follow, t_start, motion


def macro_experiment(args, inputs, out: Path) -> int:
    """§V.C: both algorithms on the 200-vehicle lane: Table 1, Fig. 11, total travel time."""
    from vehicle_sim.metrics import edie_from_trajectories, rear_travel_time
    from vehicle_sim.plots import speed_heatmap
    from vehicle_sim.scenario import load_scenario, scenario_file

    config = inputs.scenario
    if config["target_lane"]["vehicles"] < 150 and not args.scenario:  # the default scenario was not meant here
        config = load_scenario(scenario_file("macro"), split_overrides(args.overrides)[0])
    if args.quick:
        config["target_lane"]["vehicles"], config["lane_change"]["front_number"] = 60, 30
        config["lane_change"]["t0"], config["duration"] = 800.0, 1200.0
    started = time.monotonic()
    print(
        f"[macro] warming up {config['target_lane']['vehicles']} vehicles to t0 = {config['lane_change']['t0']:g} s",
        flush=True,
    )
    scene = build_scene(config, inputs.drivers)
    print(f"[macro] {scene.warmup.summary()} ({time.monotonic() - started:.1f} s)", flush=True)
    rect = (500.0, 15.0)  # |A| = L x T (m, s), the paper's
    t_end_run = scene.state.t + 120.0
    runs = {}
    for name, rule in (("existing", "leftmost"), ("proposed", "min_norm")):
        settings = {**inputs.planner, "selection": {**inputs.planner["selection"], "rule": rule}}
        state = planning_state(scene, config, settings)
        result = plan(state, settings)
        if result.selected is None:
            print(f"[macro] {name}: {result.status} {result.reason}", file=sys.stderr)
            return 1
        follow, t_start, motion = _prescribed(state, result.selected)
        x_start = float(motion.x_start[0])
        runs[name] = (run_scene(scene, config, t_end_run, motion=follow, t_start=t_start), result, x_start)
        print(f"[macro] {name} ({rule}): decisions {result.selected.decisions.tolist()}", flush=True)
    counterfactual = run_scene(scene, config, t_end_run)  # AV_LC never changes lane
    i, f = scene.av_lc, scene.follower
    x0 = scene.state.x[i]
    x_range, t_range = (x0 - rect[0] / 2, x0 + rect[0] / 2), (scene.state.t, scene.state.t + rect[1])
    lane = scene.target_lane
    window = [*lane, i]
    table, summary = [], {}
    for name, (run, result, x_start) in runs.items():
        x = run.x.copy()
        before_insertion = run.t < (run.insertion_time if run.insertion_time is not None else np.inf)
        x[before_insertion, i] = np.nan  # AV_LC counts in A once it is in the target lane
        edie = edie_from_trajectories(run.t, np.nan_to_num(x[:, window], nan=-1e9), x_range, t_range)
        rear = np.arange(f, min(f + 20, len(lane)))
        ttt = rear_travel_time(run.t, run.x, counterfactual.t, counterfactual.x, rear, x_start + 200.0, scene.state.t)
        summary[name] = {
            "flow_veh_h": edie.flow,
            "speed_m_s": edie.speed,
            "density_veh_km": edie.density,
            "distance_m": edie.total_distance,
            "time_s": edie.total_time,
            "ttt_with_lc_s": ttt.with_lane_change,
            "ttt_without_lc_s": ttt.without_lane_change,
            "ttt_difference_s": ttt.difference,
            "decisions": result.selected.decisions.tolist(),
            "safety": trajectories_safety(run, scene),
        }
        table.append((name, edie))
        speed_heatmap(
            run.t,
            run.x[:, window],
            run.v[:, window],
            out / f"heatmap_{name}.png",
            highlight=len(window) - 1,
            title=f"{name} algorithm: speed time-space (Fig. 11)",
            rectangle=(x_range, t_range),
        )
    rows = []
    for k, vehicle in enumerate(window):
        rows.append(
            [
                int(scene.ids[vehicle]) if vehicle != i else "AV_LC",
                *[round(float(e.distance[k]), 2) for _, e in table],
                *[round(float(e.time[k]), 2) for _, e in table],
            ]
        )
    write_csv(
        out / "table1.csv",
        ["vehicle", "existing_distance_m", "proposed_distance_m", "existing_time_s", "proposed_time_s"],
        [r for r in rows if any(v for v in r[1:])],
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    lines = [
        "# Macroscopic comparison (paper §V.C, Table 1)",
        "",
        f"Rectangle A: {rect[0]:g} m centred on AV_LC at t0 x {rect[1]:g} s from t0.",
        "",
        "| | existing (leftmost) | proposed (min norm) | paper existing | paper proposed |",
        "|---|---|---|---|---|",
    ]
    e, p = summary["existing"], summary["proposed"]
    lines += [
        f"| total distance (m) | {e['distance_m']:.2f} | {p['distance_m']:.2f} | 3061.68 | 3073.93 |",
        f"| total time (s) | {e['time_s']:.2f} | {p['time_s']:.2f} | 126.90 | 127.00 |",
        f"| flow (veh/h) | {e['flow_veh_h']:.2f} | {p['flow_veh_h']:.2f} | 1469.61 | 1475.49 |",
        f"| space-mean speed (m/s) | {e['speed_m_s']:.2f} | {p['speed_m_s']:.2f} | 24.13 | 24.20 |",
        f"| TTT difference, rear 20 (s) | {e['ttt_difference_s']:.2f} | {p['ttt_difference_s']:.2f} | 28.71 | 25.58 |",
        f"| strongest follower braking (m/s^2) | {e['safety']['min_follower_accel_m_s2']:.2f} "
        f"| {p['safety']['min_follower_accel_m_s2']:.2f} | - | - |",
        f"| hard / emergency braking events, collisions | {_events(e['safety'])} | {_events(p['safety'])} | - | - |",
        "",
        f"Mode {args.mode}.",
        "",
    ]
    (out / "summary.md").write_text("\n".join(lines))
    print("\n".join(lines))
    print(f"[macro] done in {time.monotonic() - started:.1f} s")
    return 0


def trajectories_safety(run, scene) -> dict:
    """Braking and collisions of an offline run (run_scene's Trajectories) from t0, for the
    target-lane vehicles behind AV_LC."""
    from vehicle_sim.braking import EMERGENCY, HARD

    behind = [j for j in scene.target_lane if scene.state.x[j] < scene.state.x[scene.av_lc]]
    return {
        "min_follower_accel_m_s2": float(run.a[:, behind].min()),
        "hard_braking_events": sum(e.kind == HARD for e in run.braking),
        "emergency_braking_events": sum(e.kind == EMERGENCY for e in run.braking),
        "collisions": len(run.collisions),
    }


def _events(safety: dict) -> str:
    return "{hard_braking_events} / {emergency_braking_events}, {collisions}".format(**safety)


def _run_cells(args, cells) -> list[tuple]:
    """Plan every (label, inputs) cell, in parallel with --jobs; results in cell order."""
    results, started = [], time.monotonic()
    with ProcessPoolExecutor(max_workers=args.jobs) if args.jobs > 1 else _Serial() as pool:
        futures = [pool.submit(plan_cell, cell_inputs) for _, cell_inputs in cells]
        for k, ((label, _), future) in enumerate(zip(cells, futures, strict=True), start=1):
            try:
                cell = future.result()
            except (ConfigError, WarmupError) as error:
                cell = {"status": "REJECTED", "reason": str(error), "front": []}
            results.append((label, cell))
            _progress(k, len(cells), f"{label}: {cell['status']}", time.monotonic() - started)
    return results


PROGRESS_WIDTH = 30  # characters of the bar on a terminal


def _progress(done: int, total: int, text: str, elapsed: float) -> None:
    """A bar with ETA on a terminal; one plain line per cell elsewhere (CI logs)."""
    eta = elapsed / done * (total - done)
    if sys.stdout.isatty():
        filled = round(PROGRESS_WIDTH * done / total)
        bar = "#" * filled + "-" * (PROGRESS_WIDTH - filled)
        end = "\n" if done == total else ""
        print(f"\r  [{bar}] {done}/{total} {elapsed:.0f} s, ETA {eta:.0f} s  {text[:40]:40}", end=end, flush=True)
    else:
        print(f"  [{done}/{total}] {text} ({elapsed:.1f} s, ETA {eta:.0f} s)", flush=True)


def _cell_inputs(args, overrides: list[str]):
    cell_args = argparse.Namespace(**vars(args))
    cell_args.overrides = [*args.overrides, *overrides]
    return inputs_from_args(cell_args)


def table2_experiment(args, inputs, out: Path) -> int:
    """§V.D Table 2: AV time headway T x minimum spacing s1, both algorithms."""
    headways = [1.0, 2.5] if args.quick else [1.0, 1.5, 2.0, 2.5]
    spacings = [7.0, 15.0] if args.quick else [7.0, 9.0, 11.0, 13.0, 15.0]
    # long headways settle slowly from the uniform start: every cell decides at 600 s instead of 300 s
    settle = ["lane_change.t0=600", "duration=900"]
    cells = [
        ((T, s1), _cell_inputs(args, [*settle, f"av.time_headway={T}", f"av.s1={s1}"]))
        for T in headways
        for s1 in spacings
    ]
    results = _run_cells(args, cells)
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


DRAWS_SEED = 7  # the random experiment's draws when no seed is given
RANDOM_DISTRIBUTIONS = {  # documented in docs/REPRODUCTION.md
    "lane_change.speed": (16.0, 25.0),  # AV_LC's speed at t0, uniform (m/s)
    "lane_change.distance_to_follower": (10.0, 50.0),  # uniform (m)
    "target_lane.penetration": (0.0, 1.0),  # uniform; order seeded random
    "target_lane.lead_speed": (20.0, 28.0),  # uniform (m/s); initial speed the same
}


def random_experiment(args, inputs, out: Path) -> int:
    """Randomly drawn scenarios: the distribution of the improvement and of infeasible cases."""
    # --seed S seeds the draws as well as NSGA-II; --seed-draws varies the draws alone
    seed = args.seed_draws if args.seed_draws is not None else args.seed if args.seed is not None else DRAWS_SEED
    rng = np.random.default_rng(seed)
    print(f"[random] draws seeded with {seed}", flush=True)
    count = 4 if args.quick else args.n
    cells = []
    for k in range(count):
        draw = {key: float(np.round(rng.uniform(*bounds), 1)) for key, bounds in RANDOM_DISTRIBUTIONS.items()}
        overrides = [f"{key}={value}" for key, value in draw.items()]
        overrides += [
            "target_lane.order=random",
            f"seed={int(rng.integers(2**31 - 1))}",
            f"target_lane.initial_speed={draw['target_lane.lead_speed']}",
        ]
        try:
            cells.append((f"draw {k}", _cell_inputs(args, overrides)))
        except ConfigError as error:
            print(f"  draw {k}: rejected ({error})")
    results = _run_cells(args, cells)
    improvements = [c["improvement"] for _, c in results if "improvement" in c]
    infeasible = sum(1 for _, c in results if c["status"] == "INFEASIBLE")
    rejected = sum(1 for _, c in results if c["status"] == "REJECTED")  # e.g. AV_LC placed alongside a vehicle
    write_csv(
        out / "random.csv",
        ["draw", "status", "improvement_percent"],
        [[label, c["status"], c.get("improvement", np.nan)] for label, c in results],
    )
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.hist(improvements, bins=20)
    ax.set(
        xlabel="total cost reduction vs leftmost (%)",
        ylabel="scenarios",
        title=f"{len(improvements)} feasible of {len(results)} drawn scenarios",
    )
    save_figure(fig, out / "improvement_histogram.png")
    text = (
        (
            f"# Random scenarios\n\n{len(results)} drawn: {infeasible} without a feasible plan, {rejected} rejected "
            f"by the scenario checks; reduction "
            f"median {np.median(improvements):.2f} %, range {min(improvements):.2f} .. {max(improvements):.2f} %\n"
            if improvements
            else "# Random scenarios\n\nno feasible scenario\n"
        )
        + "\n".join(safety_summary([cell for _, cell in results]))
        + "\n"
    )
    (out / "summary.md").write_text(text)
    print(text)
    return 0


def weights_experiment(args, inputs, out: Path) -> int:
    """The §V.B plan over the simplex of the unstated cost weights (its own module)."""
    from paretolane.weights_experiment import weights_experiment as run

    return run(args, inputs, out)


EXPERIMENTS = {
    "scenario": scenario_experiment,
    "sensitivity": sensitivity_experiment,
    "macro": macro_experiment,
    "table2": table2_experiment,
    "random": random_experiment,
    "weights": weights_experiment,
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", choices=sorted(EXPERIMENTS), help="which experiment")
    parser.add_argument("--jobs", type=at_least(int, 1), default=1, help="parallel processes for independent cells")
    parser.add_argument("--quick", action="store_true", help="reduced version (fewer generations and cells)")
    parser.add_argument("--out", type=Path, default=Path("runs/experiments"), help="parent output folder")
    parser.add_argument("--n", type=at_least(int, 1), default=40, help="random: scenarios to draw")
    parser.add_argument(
        "--seed-draws",
        dest="seed_draws",
        type=int,
        help=f"random: seed of the draws alone (default: --seed if given, else {DRAWS_SEED})",
    )
    add_input_arguments(parser)


def main(args: argparse.Namespace) -> int:
    if args.quick:
        args.overrides = [*QUICK_SOLVER, *args.overrides]
    inputs = inputs_from_args(args)  # ConfigError / WarmupError: cli.main reports them
    out = args.out / (args.name if args.mode == DEFAULT_MODE else f"{args.name}-{args.mode}")
    out.mkdir(parents=True, exist_ok=True)
    (out / "metadata.json").write_text(json.dumps(provenance(args, inputs), indent=2, default=str))
    return EXPERIMENTS[args.name](args, inputs, out)
