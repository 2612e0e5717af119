"""`experiment peers`: the RSU against the planners users would run instead, on the same scenes.

Scenes: the paper's default scene, the Table 2 cells (AV time headway x minimum spacing) and
the mismatch campaign's scene draws (its seed and distributions) with the drivers drawn at
spread 0 and 1 (no noise). Arms, each in the offline closed loop (simulator step, MPC
tracker, bicycle plant, onboard safety layer), AV_LC following on IDM once it is in the
target lane: `pareto` (the paper's selection) and `leftmost` (its baseline), planned once by
the RSU at t0; `mobil-p<p>` (MOBIL decides, a quintic of `mobil.duration` drives it:
`offline.peer_runs.mobil_run`); `frenet` (CommonRoad's reactive planner, replanning from t0:
`peer_runs.frenet_run`). A case an arm cannot do (no plan, never changes lanes) counts as its
failure with the reason. Measured per arm and case: realised J_LC, J_TF and their sum (from
t0 to the RSU's horizon), the followers' hardest braking and braking events, collisions, min
TTC, max DRAC, PET (vehicle_sim.metrics.safety), the lane change's start and duration, each
planner's time per decision (wall clock, reported, never compared).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError
from mpc_tracker.settings import load_mpc_settings
from rsu_planner.planner import plan
from rsu_planner.settings import prediction_drivers
from rsu_planner.state import planning_state
from vehicle_sim.metrics.safety import run_safety
from vehicle_sim.plots import pyplot, save_figure
from vehicle_sim.scenario import WarmupError, as_observed, build_scene

from paretolane.experiments.case_store import CaseStore, task_key
from paretolane.experiments.common import cell_inputs, write_csv, write_summary
from paretolane.experiments.executors import run_tasks
from paretolane.experiments.intervals import paired_t_interval, t_interval
from paretolane.experiments.mismatch import MISMATCH_SEED, scenario_draws, spread_overrides
from paretolane.offline.closed_loop import closed_loop_run
from paretolane.offline.peer_runs import frenet_run, mobil_run
from paretolane.peers.settings import load_peers
from paretolane.recording.runlog import realised_costs

PEER_DRAWS, QUICK_PEER_DRAWS = 10, 1  # scene draws per spread (--n overrides PEER_DRAWS)
SPREADS = (0.0, 1.0)
TABLE2_CELLS = [(T, s1) for T in (1.0, 1.5, 2.0, 2.5) for s1 in (7.0, 9.0, 11.0, 13.0, 15.0)]
TABLE2_SETTLE = ["lane_change.t0=600", "duration=900"]  # as experiment table2
SAFETY_KEYS = ("collisions", "hard_braking_events", "emergency_braking_events", "min_follower_accel_m_s2",
               "min_ttc_s", "max_drac_m_s2", "pet_s")  # fmt: skip
FIGURES = ("total", "j_lc", "j_tf", *SAFETY_KEYS, "t_start", "duration")


def arm_names(peers: dict) -> list[str]:
    return ["pareto", "leftmost", *(f"mobil-p{p:g}" for p in peers["mobil"]["politeness"]), "frenet"]


def peer_tasks(args, inputs) -> list[dict]:
    """One task per scene, in a fixed order: the default scene, the Table 2 cells, the draws."""
    scenes = [("default", [])]
    if not args.quick:
        scenes += [(f"table2-T{T:g}-s{s1:g}", [*TABLE2_SETTLE, f"av.time_headway={T}", f"av.s1={s1}"])
                   for T, s1 in TABLE2_CELLS]  # fmt: skip
    seed = args.seed_draws[0] if args.seed_draws else (args.seed if args.seed is not None else MISMATCH_SEED)
    draws = scenario_draws(seed, QUICK_PEER_DRAWS if args.quick else (args.n or PEER_DRAWS))
    for spread in SPREADS:
        scenes += [(f"draw{k:03d}-spread{spread:g}", draw + spread_overrides(inputs.drivers, spread))
                   for k, draw in enumerate(draws)]  # fmt: skip
    mpc, peers = load_mpc_settings(), load_peers()
    tasks = []
    for name, overrides in scenes:
        task = {"id": name, "mpc": mpc, "peers": peers}
        try:
            cell = cell_inputs(args, overrides)
        except ConfigError as error:
            task["rejected"] = str(error)
        else:
            task.update(scenario=cell.scenario, drivers=cell.drivers, planner=cell.planner)
        task["key"] = task_key(task)
        tasks.append(task)
    return tasks


def run_peer_case(task: dict) -> dict:
    """Every arm on one scene (picklable in, JSON-ready out); wall times under "latency_ms"."""
    case = {"id": task["id"]}
    if "rejected" in task:
        return {**case, "status": "REJECTED", "reason": task["rejected"]}
    config, drivers, settings, mpc, peers = (task[k] for k in ("scenario", "drivers", "planner", "mpc", "peers"))
    try:
        scene = build_scene(config, drivers)
    except (ConfigError, WarmupError) as error:
        return {**case, "status": "REJECTED", "reason": str(error)}
    state = planning_state(scene, config, settings)
    t0, t_end = state.t0, state.t0 + state.steps * state.dt
    result = plan(state, settings)
    case.update(status="OK", rsu_status=result.status, arms={}, latency_ms={})
    observed = as_observed(scene, prediction_drivers(settings))
    desired = {int(v): float(observed.params.desired_speed[j]) for j, v in enumerate(scene.ids)}
    v0_lc = float(observed.params.desired_speed[scene.av_lc])

    def measure(name: str, log, t_start, duration) -> None:
        costs = realised_costs(log, settings, v0_lc, desired, t0, t_end)
        safety = run_safety(log, drivers, t0)
        case["arms"][name] = {
            "changed": True, "reason": "", "total": costs.j_lc + costs.j_tf, "j_lc": costs.j_lc, "j_tf": costs.j_tf,
            **{k: safety[k] for k in SAFETY_KEYS}, "t_start": t_start - t0, "duration": duration,
            "guard_steps": len(log.guard),
        }  # fmt: skip

    for name, choice in (("pareto", result.selected), ("leftmost", result.baseline)):
        if choice is None:
            case["arms"][name] = {"changed": False, "reason": f"RSU {result.status}: {result.reason}"}
            continue
        log = closed_loop_run(scene, config, state, choice.decisions, mpc, t_end, None, True)
        measure(name, log, t0 + float(choice.decisions[0]), float(choice.decisions[1]))
        case["latency_ms"][name] = [1e3 * result.wall_time]
    for p in peers["mobil"]["politeness"]:
        name = f"mobil-p{p:g}"
        run = mobil_run(scene, config, settings, mpc, t_end, peers["mobil"], p)
        _peer_result(case, name, run, measure)
    planner = _frenet_planner(scene, config, mpc, peers["frenet"])
    run = frenet_run(scene, config, settings, mpc, t_end, peers["frenet"], planner)
    _peer_result(case, "frenet", run, measure)
    return case


def _peer_result(case: dict, name: str, run, measure) -> None:
    case["latency_ms"][name] = [1e3 * t for t in run.plan_times]
    if run.t_start is None:
        reason = "no lane change by the horizon's end" + (f"; {run.reason}" if run.reason else "")
        case["arms"][name] = {"changed": False, "reason": reason}
        return
    measure(name, run.log, run.t_start, run.log.plan.duration)
    case["arms"][name]["plan_failures"] = run.failures


def _frenet_planner(scene, config: dict, mpc: dict, frenet: dict):
    from paretolane.peers.frenet import FrenetPlanner

    i = scene.av_lc
    return FrenetPlanner(
        config["lane_change"]["lane_width"], float(scene.params.length[i]), float(scene.params.width[i]),
        mpc["wheelbase"], -mpc["bounds"]["accel_min"], frenet["horizon_steps"], config["dt"],
        frenet["road_behind"], frenet["road_ahead"],
        (frenet["replan_longitudinal_deviation"], frenet["replan_lateral_deviation"]),
    )  # fmt: skip


def peers_experiment(args, inputs, out: Path) -> int:
    tasks = peer_tasks(args, inputs)
    names = arm_names(tasks[0]["peers"])
    print(
        f"[peers] {len(tasks)} scenes x {len(names)} arms, executor {args.executor}, {args.jobs} worker(s)", flush=True
    )
    cases = CaseStore(out, "peers", fields=("id", "status"))
    done, todo = cases.split(tasks)
    if done:
        print(f"[peers] {len(done)} scenes already in {cases.folder}", flush=True)
    started = time.monotonic()

    def store(task: dict, result: dict) -> None:  # as each scene ends: a kill loses only what runs
        done[task["id"]] = cases.store(task, result)

    run_tasks(run_peer_case, todo, args.executor, args.jobs, args.address, lambda t, r: f"{t['id']}: {r['status']}",
              store)  # fmt: skip
    print(f"[peers] {len(todo)} scenes in {time.monotonic() - started:.1f} s", flush=True)
    write_outputs([done[task["id"]] for task in tasks], names, out)
    return 0


def _value(case: dict, name: str, key: str) -> float:
    arm = case.get("arms", {}).get(name, {})
    value = arm.get(key) if arm.get("changed") else None
    return np.nan if value is None else float(value)


def write_outputs(results: list[dict], names: list[str], out: Path) -> None:
    header = ["scene", "status", "arm", "changed", "reason", *FIGURES, "latency_p50_ms", "latency_p90_ms"]
    rows = []
    for case in results:
        for name in names:
            arm = case.get("arms", {}).get(name, {})
            latency = case.get("latency_ms", {}).get(name, [])
            p50, p90 = (np.percentile(latency, q) if latency else np.nan for q in (50, 90))
            rows.append([case["id"], case["status"], name, int(bool(arm.get("changed"))),
                         arm.get("reason", case.get("reason", "")), *(_value(case, name, k) for k in FIGURES),
                         p50, p90])  # fmt: skip
    write_csv(out / "cases.csv", header, rows)
    lines = summary_lines(results, names)
    plot(results, names, out)
    write_summary(out, "\n".join(lines) + "\n")


def _cell(values) -> str:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    if not values.size:
        return "-"
    low, high = t_interval(values)
    return f"{values.mean():.2f}" + (f" [{low:.2f}, {high:.2f}]" if np.isfinite(low) else "")


def summary_lines(results: list[dict], names: list[str]) -> list[str]:
    ok = [c for c in results if c["status"] == "OK"]
    lines = [
        "# The RSU against its peers",
        "",
        f"{len(ok)} scenes ({len(results) - len(ok)} rejected). Means over the scenes an arm changed lanes in, "
        "with Student-t 95 % intervals; paired differences to `pareto` over the scenes both did.",
        "",
        "| arm | changed | total J | J_LC | J_TF | hardest follower braking (m/s²) | collisions | min TTC (s) "
        "| max DRAC (m/s²) | start after t0 (s) | decision p50 / p90 (ms) | total J - pareto's |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in names:
        changed = [c for c in ok if c["arms"][name].get("changed")]
        latency = [t for c in ok for t in c["latency_ms"].get(name, [])]
        p50, p90 = (np.percentile(latency, q) if latency else np.nan for q in (50, 90))
        both = [c for c in changed if c["arms"]["pareto"].get("changed")]
        mean, low, high = paired_t_interval([_value(c, name, "total") for c in both],
                                            [_value(c, "pareto", "total") for c in both])  # fmt: skip
        diff = "-" if name == "pareto" or not both else f"{mean:+.2f} [{low:+.2f}, {high:+.2f}]"
        collisions = int(np.nansum([_value(c, name, "collisions") for c in changed]))
        lines.append(
            f"| {name} | {len(changed)}/{len(ok)} | {_cell([_value(c, name, 'total') for c in changed])} "
            f"| {_cell([_value(c, name, 'j_lc') for c in changed])} "
            f"| {_cell([_value(c, name, 'j_tf') for c in changed])} "
            f"| {_cell([_value(c, name, 'min_follower_accel_m_s2') for c in changed])} | {collisions} "
            f"| {_cell([_value(c, name, 'min_ttc_s') for c in changed])} "
            f"| {_cell([_value(c, name, 'max_drac_m_s2') for c in changed])} "
            f"| {_cell([_value(c, name, 't_start') for c in changed])} | {p50:.1f} / {p90:.1f} | {diff} |"
        )
    failed = [
        (c["id"], name, c["arms"][name]["reason"]) for c in ok for name in names if not c["arms"][name].get("changed")
    ]
    if failed:
        lines += ["", "Failures (an arm that did not change lanes in a scene, with its reason):", ""]
        lines += [f"- {scene}, {name}: {reason}" for scene, name, reason in failed]
    lines += ["", "Per scene and arm: cases.csv. Plot: summary.png (total cost and hardest follower braking per arm)."]
    return lines


def plot(results: list[dict], names: list[str], out: Path) -> None:
    plt = pyplot()
    ok = [c for c in results if c["status"] == "OK"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, key, label in ((axes[0], "total", "realised total cost J_LC + J_TF"),
                           (axes[1], "min_follower_accel_m_s2", "hardest follower braking (m/s²)")):  # fmt: skip
        data = [[v for c in ok if np.isfinite(v := _value(c, name, key))] for name in names]
        ax.boxplot([d if d else [np.nan] for d in data], tick_labels=names)
        ax.set_title(label)
        ax.tick_params(axis="x", rotation=30)
    fig.tight_layout()
    save_figure(fig, out / "summary.png")
