"""`experiment mismatch`: the plan-once RSU against drivers who are not the model it assumes.

Every case draws a scenario as `experiment random` does and plans it with the RSU's nominal
driver model (planner.yaml's `prediction`, set to the classes' nominal values), while the
simulated human drivers are drawn per vehicle around those values (`DRIVER_SPREADS` times
the setting's spread multiplier) and, in the noisy settings, drive with coloured
acceleration noise (`NOISE`). Each case runs the arms of `ARMS` in the offline closed loop
(simulator step, MPC tracker, bicycle plant: the nodes' code without DDS): the selected and
the baseline (leftmost) plan once, the selected plan with car following after t_end, and the
receding-horizon RSU with its safety check held to its own prediction or to the RSS rule;
measured: collisions, TTC, PET, DRAC, braking events, realised cost.

Spread 0 without noise is the paper's perfect prediction: its plans are the ones the other
experiments make for the same scenarios. Cases already in the output folder (same inputs)
are not run again, and the results are the same for any --jobs and either executor.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError
from mpc_tracker.settings import load_mpc_settings
from rsu_planner.planner import plan
from rsu_planner.receding import ABORT, BRAKE, CANCEL, SWITCH
from rsu_planner.settings import prediction_drivers
from rsu_planner.state import planning_state
from vehicle_sim.metrics.safety import run_safety
from vehicle_sim.plots import pyplot, save_figure
from vehicle_sim.scenario import WarmupError, as_observed, build_scene

from paretolane.experiments.case_store import CaseStore, task_key
from paretolane.experiments.common import cell_inputs, write_csv
from paretolane.experiments.executors import run_tasks
from paretolane.experiments.intervals import bootstrap, wilson
from paretolane.offline.closed_loop import closed_loop_run, receding_run
from paretolane.recording.runlog import realised_costs
from paretolane.report.machine import cpu_reference

MISMATCH_SEED = 11  # the scenario draws when no --seed-draws / --seed is given
SPREADS, QUICK_SPREADS = (0.0, 0.5, 1.0, 1.5, 2.0), (0.0, 1.0)
DRAWS, QUICK_DRAWS = 50, 3  # scenarios per setting (--n overrides DRAWS)
# Scenario variables, uniform; as `experiment random`, with the lead speed kept below the
# slowest drawn human's desired speed (0.9 x 33 m/s) so that every drawn platoon can settle.
SCENARIO_DISTRIBUTIONS = {
    "lane_change.speed": (16.0, 25.0),  # AV_LC's speed at t0 (m/s)
    "lane_change.distance_to_follower": (10.0, 50.0),  # (m)
    "target_lane.penetration": (0.0, 1.0),  # share of AVs, in seeded random order
    "target_lane.lead_speed": (20.0, 26.0),  # (m/s); the initial speed the same
}
# Human drivers' spread at multiplier 1: truncated normals about the class's nominal value
# (key: sd, lower and upper truncation), absolute or relative to the nominal value.
# Sources and reasons in docs/ROBUSTNESS.md. Automated vehicles keep their nominal values:
# their controllers are the RSU's partners (their parameters can be communicated).
DRIVER_SPREADS = {
    "hv.reaction_time": ("absolute", 0.3, 0.6, 1.8),  # s: brake reaction times 0.6-1.8 s
    "hv.desired_speed": ("relative", 0.05, 0.9, 1.1),  # +-10 %
    "hv.max_accel": ("relative", 0.15, 0.7, 1.3),  # +-30 %
}
NOISE = ["hv.noise_sigma=0.2", "hv.noise_correlation_time=1.4"]  # MA-IDM fitted on HighD: ~0.2 m/s^2, ~1.4 s
# The closed-loop arms of every case: plan once (selected, baseline), as the node graph runs them
# (AV_LC holds its lane and final speed after t_end); the selected plan with AV_LC following on
# IDM after t_end; the receding-horizon RSU (replans every REPLAN_INTERVAL s, follows after t_end),
# its active plan's RSS check held to the plan's own prediction (the default) or to the rule itself.
ARMS = ("selected", "baseline", "selected_follow", "receding", "receding_rule")
RECEDING_ARMS = {"receding": "plan", "receding_rule": "rule"}  # arm -> safety_check.active_against
REPLAN_INTERVAL = 0.5  # s


def spread_overrides(drivers: dict, factor: float) -> list[str]:
    """Driver overrides that draw each spread key about its nominal value, sd times `factor`."""
    out = []
    for key, (kind, sd, low, high) in DRIVER_SPREADS.items():
        klass, name = key.split(".")
        centre = float(drivers[klass][name])
        scale = centre if kind == "relative" else 1.0
        if factor == 0.0:
            continue  # the nominal number itself: bit for bit today's drivers
        spec = (
            f"dist: normal, mean: {centre!r}, sd: {sd * scale * factor!r}, min: {low * scale!r}, max: {high * scale!r}"
        )
        out.append(f"{key}={{{spec}}}")
    return out


def draw_seeds(args) -> tuple[int, ...]:
    """--seed-draws (one or several), else --seed, else MISMATCH_SEED."""
    if args.seed_draws is not None:
        return tuple(args.seed_draws)
    return (args.seed if args.seed is not None else MISMATCH_SEED,)


def scenario_draws(seed: int, draws: int) -> list[list[str]]:
    """The scenario overrides of `draws` scenes drawn from SCENARIO_DISTRIBUTIONS with `seed`."""
    rng = np.random.default_rng(seed)
    scenarios = []
    for _ in range(draws):
        draw = {key: float(np.round(rng.uniform(*bounds), 1)) for key, bounds in SCENARIO_DISTRIBUTIONS.items()}
        scenarios.append(
            [f"{key}={value}" for key, value in draw.items()]
            + [
                "target_lane.order=random",
                f"seed={int(rng.integers(2**31 - 1))}",
                f"target_lane.initial_speed={draw['target_lane.lead_speed']}",
            ]
        )
    return scenarios


def case_tasks(args, inputs, seed: int | None = None, prefix: str = "") -> list[dict]:
    """One task per (spread, draw) of the draws seeded with `seed` (default: the first of
    `draw_seeds`), in a fixed order, ids led by `prefix`: both noise settings of a scenario share
    its warm-up and its plan (the RSU sees the same state either way), so a task yields two cases."""
    seed = draw_seeds(args)[0] if seed is None else seed
    scenarios = scenario_draws(seed, QUICK_DRAWS if args.quick else (args.n or DRAWS))
    mpc = load_mpc_settings()
    tasks = []
    for spread in QUICK_SPREADS if args.quick else SPREADS:
        for k, scenario in enumerate(scenarios):
            task = {"id": f"{prefix}spread{spread:g}-draw{k:03d}", "spread": spread, "draw": k, "arms": ARMS}
            if prefix:
                task["seed"] = seed
            try:
                cell = cell_inputs(args, scenario + spread_overrides(inputs.drivers, spread) + NOISE)
            except ConfigError as error:
                task["rejected"] = str(error)
            else:
                task.update(scenario=cell.scenario, drivers=cell.drivers, planner=cell.planner, mpc=mpc)
            task["key"] = task_key(task)
            tasks.append(task)
    return tasks


def run_case(task: dict) -> list[dict]:
    """Plan one scenario with the RSU's model; run the selected and the baseline plan closed-loop
    in the drawn world without and with noise: two cases (picklable in, JSON-ready out; no
    wall times, which differ run to run)."""
    base = {key: task[key] for key in ("spread", "draw")} | {"seed": task.get("seed")}
    cases = [{**base, "id": f"{task['id']}-noise{noise}", "noise": bool(noise)} for noise in (0, 1)]
    if "rejected" in task:
        return [{**case, "status": "REJECTED", "reason": task["rejected"]} for case in cases]
    config, drivers, settings = task["scenario"], task["drivers"], task["planner"]
    try:
        noisy = build_scene(config, drivers)  # the warm-up is noise-free: one scene for both
    except (ConfigError, WarmupError) as error:
        return [{**case, "status": "REJECTED", "reason": str(error)} for case in cases]
    quiet = replace(noisy, params=noisy.params.subset(slice(None)))
    quiet.params.noise_sigma = np.zeros_like(noisy.params.noise_sigma)
    state = planning_state(noisy, config, settings)
    result = plan(state, settings)
    for case in cases:
        case.update(status=result.status, reason=result.reason)
    if result.selected is None:
        return cases
    t_end = state.t0 + state.steps * state.dt
    observed = as_observed(noisy, prediction_drivers(settings))  # the cost's desired speeds: the RSU's
    desired = {int(v): float(observed.params.desired_speed[j]) for j, v in enumerate(noisy.ids)}
    v0_lc = float(observed.params.desired_speed[noisy.av_lc])
    for case, scene in zip(cases, (quiet, noisy), strict=True):
        case["front"] = result.front_objectives.tolist()
        runs = [
            (name, choice, closed_loop_run(scene, config, state, choice.decisions, task["mpc"], t_end, None, follow))
            for name, choice, follow in (
                ("selected", result.selected, False),
                ("baseline", result.baseline, False),
                ("selected_follow", result.selected, True),
            )
        ]
        planners = {}
        for name, against in RECEDING_ARMS.items():
            receding = {
                **settings,
                "replan": {**settings["replan"], "interval": REPLAN_INTERVAL},
                "safety_check": {**settings["safety_check"], "active_against": against},
            }
            log, planners[name] = receding_run(scene, config, receding, task["mpc"], t_end, None, result)
            runs.append((name, result.selected, log))
        for name, choice, log in runs:
            costs = realised_costs(log, settings, v0_lc, desired, state.t0, t_end)
            safety = run_safety(log, drivers, state.t0)
            case[name] = {
                "decisions": choice.decisions.tolist(),
                "predicted": choice.total,
                "realised": costs.j_lc + costs.j_tf,
                **{k: safety[k] for k in SAFETY_KEYS},
                "guard_steps": len(log.guard),  # commands the onboard safety layer bounded
            }
        for name, planner in planners.items():
            actions = [d.action for d in planner.log]
            case[name].update({a: actions.count(a) for a in (SWITCH, CANCEL, ABORT, BRAKE)})
    return cases


SAFETY_KEYS = (
    "collisions",
    "hard_braking_events",
    "emergency_braking_events",
    "min_follower_accel_m_s2",
    "min_ttc_s",
    "max_drac_m_s2",
    "min_net_gap_m",
    "pet_s",
)


def mismatch_experiment(args, inputs, out: Path) -> int:
    seeds = draw_seeds(args)
    if len(seeds) == 1:
        tasks = case_tasks(args, inputs, seeds[0])
    else:  # several draws: each one's cases under its own ids, pooled
        tasks = [task for seed in seeds for task in case_tasks(args, inputs, seed, f"seed{seed}-")]
    cases = CaseStore(out, "mismatch")
    done, todo = cases.split(tasks)
    print(f"machine speed: a fixed Python loop takes {1e3 * cpu_reference():.0f} ms (lower is faster)", flush=True)
    print(
        f"[mismatch] {2 * len(tasks)} cases ({2 * len(done)} already in {cases.folder}), "
        f"executor {args.executor}, {args.jobs} worker(s)",
        flush=True,
    )
    started = time.monotonic()

    def store(task: dict, result: list[dict]) -> None:  # as each task ends: a kill loses only what runs
        done[task["id"]] = cases.store(task, result)

    run_tasks(run_case, todo, args.executor, args.jobs, args.address, lambda t, r: f"{t['id']}: {r[0]['status']}",
              store)  # fmt: skip
    wall = time.monotonic() - started
    if todo:
        rate = 2 * len(todo) / wall / args.jobs
        print(f"[mismatch] {2 * len(todo)} cases in {wall:.1f} s: {rate:.2f} cases/s per worker ({args.jobs} workers)")
    results = [case for task in tasks for case in done[task["id"]]]
    write_outputs(results, out)
    if len(seeds) > 1:
        write_seed_summary(results, seeds, out)
    return 0


def _ttc(case: dict, name: str) -> float:
    value = case[name]["min_ttc_s"]
    return np.inf if value is None else value


def setting_rows(results: list[dict]) -> list[dict]:
    """One row of figures per (spread, noise) setting."""
    rows = []
    for spread in sorted({r["spread"] for r in results}):
        for noise in (False, True):
            group = [r for r in results if r["spread"] == spread and r["noise"] == noise]
            if not group:
                continue
            planned = [r for r in group if "selected" in r]
            row = {"spread": spread, "noise": noise, "cases": len(group), "planned": len(planned)}
            row["rejected"] = sum(r["status"] == "REJECTED" for r in group)
            for name in ARMS:
                row[f"{name}_collision_rate"] = _rate(planned, lambda r, n=name: r[n]["collisions"] > 0)
                row[f"{name}_hard_braking_rate"] = _rate(planned, lambda r, n=name: r[n]["hard_braking_events"] > 0)
            ttc = np.array([_ttc(r, "selected") for r in planned])
            for p in (1, 5, 50):
                row[f"ttc_p{p}_s"] = float(np.percentile(ttc, p, method="lower")) if ttc.size else np.nan
            for arm in RECEDING_ARMS:
                ttc_rh = np.array([_ttc(r, arm) for r in planned])
                row[f"{arm}_ttc_p5_s"] = float(np.percentile(ttc_rh, 5, method="lower")) if ttc_rh.size else np.nan
                rh_cost = np.array([r[arm]["realised"] / r["selected"]["realised"] for r in planned])
                row[f"{arm}_cost_ratio_median"] = float(np.median(rh_cost)) if rh_cost.size else np.nan
                for action in (SWITCH, CANCEL, ABORT, BRAKE):
                    row[f"{arm}_{action}_rate"] = _rate(planned, lambda r, a=action, n=arm: r[n].get(a, 0) > 0)
            ratio = np.array([r["selected"]["realised"] / r["selected"]["predicted"] for r in planned])
            gain = np.array(
                [100 * (1 - r["selected"]["realised"] / r["baseline"]["realised"]) for r in planned]
            )  # realised improvement of the selected plan over the baseline (%)
            predicted = np.array([100 * (1 - r["selected"]["predicted"] / r["baseline"]["predicted"]) for r in planned])
            for label, values in (("cost_ratio", ratio), ("realised_gain", gain), ("predicted_gain", predicted)):
                q = np.percentile(values, [25, 50, 75]) if values.size else [np.nan] * 3
                row[f"{label}_p25"], row[f"{label}_median"], row[f"{label}_p75"] = (float(v) for v in q)
            rows.append(row)
    return rows


def _rate(cases: list[dict], condition) -> float:
    return float(np.mean([condition(c) for c in cases])) if cases else np.nan


def write_outputs(results: list[dict], out: Path) -> None:
    header = ["case", "spread", "noise", "draw", "status"]
    per_plan = ["predicted", "realised", *SAFETY_KEYS]
    header += [f"{name}_{k}" for name in ARMS for k in per_plan]
    table = []
    for r in results:
        row = [r["id"], r["spread"], int(r["noise"]), r["draw"], r["status"]]
        for name in ARMS:
            row += [r[name][k] if name in r else "" for k in per_plan]
        table.append(row)
    write_csv(out / "cases.csv", header, table)
    rows = setting_rows(results)
    write_csv(out / "settings.csv", list(rows[0]), [list(row.values()) for row in rows])
    plots(results, rows, out)
    lines = [
        "# Mismatch: the plan-once RSU against drivers it does not know",
        "",
        "Human drivers drawn per vehicle about the RSU's nominal model (spread x the multiplier; see "
        "docs/ROBUSTNESS.md), with and without coloured acceleration noise; each plan run closed-loop "
        "(simulator, MPC tracker, bicycle). Rates are over the planned cases.",
        "",
        "| spread | noise | cases | planned | collisions sel / base | hard braking sel / base "
        "| min TTC p1 / p5 / p50 (s) | realised / predicted cost, median [IQR] "
        "| realised gain over baseline %, median [IQR] | predicted gain % |",
        "|---:|---|---:|---:|---|---|---|---|---|---:|",
    ]
    rh_lines = [
        "",
        "Receding horizon (replans every 0.5 s; after t_end AV_LC follows on IDM; its active plan's RSS check "
        "held to the plan's own prediction, or to the rule itself) against the plan-once selected plan, "
        "tracked as the node graph does (holding v_end) and with IDM after t_end (follow):",
        "",
        "| spread | noise | collisions sel / follow / receding / rule | min TTC p5 sel / receding / rule (s) "
        "| realised cost / sel, median, receding / rule | switch / cancel / abort / brake, receding "
        "| the same, rule |",
        "|---:|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['spread']:g} | {'on' if row['noise'] else 'off'} | {row['cases']} | {row['planned']} "
            f"| {row['selected_collision_rate']:.1%} / {row['baseline_collision_rate']:.1%} "
            f"| {row['selected_hard_braking_rate']:.1%} / {row['baseline_hard_braking_rate']:.1%} "
            f"| {row['ttc_p1_s']:.2f} / {row['ttc_p5_s']:.2f} / {row['ttc_p50_s']:.2f} "
            f"| {row['cost_ratio_median']:.3f} [{row['cost_ratio_p25']:.3f}, {row['cost_ratio_p75']:.3f}] "
            f"| {row['realised_gain_median']:.1f} [{row['realised_gain_p25']:.1f}, {row['realised_gain_p75']:.1f}] "
            f"| {row['predicted_gain_median']:.1f} |"
        )
        actions = [
            " / ".join(f"{row[f'{arm}_{a}_rate']:.0%}" for a in (SWITCH, CANCEL, ABORT, BRAKE)) for arm in RECEDING_ARMS
        ]
        rh_lines.append(
            f"| {row['spread']:g} | {'on' if row['noise'] else 'off'} "
            f"| {row['selected_collision_rate']:.1%} / {row['selected_follow_collision_rate']:.1%} "
            f"/ {row['receding_collision_rate']:.1%} / {row['receding_rule_collision_rate']:.1%} "
            f"| {row['ttc_p5_s']:.2f} / {row['receding_ttc_p5_s']:.2f} / {row['receding_rule_ttc_p5_s']:.2f} "
            f"| {row['receding_cost_ratio_median']:.3f} / {row['receding_rule_cost_ratio_median']:.3f} "
            f"| {actions[0]} | {actions[1]} |"
        )
    lines += rh_lines
    lines += ["", "Files: cases.csv (one row per case), settings.csv, ttc_cdf.png, degradation.png, cases/*.json."]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def seed_rows(results: list[dict], seeds: tuple[int, ...]) -> list[dict]:
    """Per (spread, noise) setting and arm, over the pooled draws of every seed: the collision
    rate with its Wilson interval, the min-TTC p5 and the realised cost over the plan-once
    selected plan's (median) each with a bootstrap interval, and each seed's value of each."""
    rows = []
    settings = sorted({(r["spread"], r["noise"]) for r in results})
    for k, (spread, noise) in enumerate(settings):
        group = [r for r in results if r["spread"] == spread and r["noise"] == noise and "selected" in r]
        for arm in ARMS:
            row = {"spread": spread, "noise": noise, "arm": arm, "planned": len(group)}
            collided = [r[arm]["collisions"] > 0 for r in group]
            row["collision_rate"] = float(np.mean(collided)) if group else np.nan
            row["collision_low"], row["collision_high"] = wilson(sum(collided), len(group))
            ttc = np.array([_ttc(r, arm) for r in group])
            row["ttc_p5_s"] = _p5(ttc)
            row["ttc_p5_low"], row["ttc_p5_high"] = bootstrap(ttc, _p5, seed=1000 + k)
            cost = np.array([r[arm]["realised"] / r["selected"]["realised"] for r in group])
            row["cost_ratio_median"] = float(np.median(cost)) if cost.size else np.nan
            row["cost_ratio_low"], row["cost_ratio_high"] = bootstrap(cost, np.median, seed=2000 + k)
            row["guard_rate"] = _rate(group, lambda r, a=arm: r[a].get("guard_steps", 0) > 0)
            for seed in seeds:
                own = [r for r in group if r["seed"] == seed]
                row[f"seed{seed}_collision_rate"] = _rate(own, lambda r, a=arm: r[a]["collisions"] > 0)
                row[f"seed{seed}_ttc_p5_s"] = _p5(np.array([_ttc(r, arm) for r in own]))
                ratio = [r[arm]["realised"] / r["selected"]["realised"] for r in own]
                row[f"seed{seed}_cost_ratio_median"] = float(np.median(ratio)) if ratio else np.nan
            rows.append(row)
    return rows


def _p5(values: np.ndarray) -> float:
    return float(np.percentile(values, 5, method="lower")) if values.size else np.nan


def write_seed_summary(results: list[dict], seeds: tuple[int, ...], out: Path) -> None:
    """seeds.csv and seeds.md: the campaign over several draws, pooled with 95 % intervals."""
    rows = seed_rows(results, seeds)
    write_csv(out / "seeds.csv", list(rows[0]), [list(row.values()) for row in rows])
    per_seed = " / ".join(str(seed) for seed in seeds)
    lines = [
        f"# Mismatch over {len(seeds)} draws of the scenarios (seeds {', '.join(map(str, seeds))}), pooled",
        "",
        "Per setting and arm, over every planned case of every draw: the collision rate [Wilson 95 %], the "
        "min-TTC p5 and the median realised cost over the plan-once selected plan's [bootstrap 95 %], each "
        f"draw's own value (seeds {per_seed}), and the share of cases in which the onboard layer acted.",
        "",
        "| spread | noise | arm | planned | collisions [95 %] | per draw | min TTC p5 (s) [95 %] | per draw "
        "| cost / selected [95 %] | per draw | layer acted |",
        "|---:|---|---|---:|---|---|---|---|---|---|---:|",
    ]
    for row in rows:

        def each(name: str, form: str, row=row) -> str:
            return " / ".join(format(row[f"seed{seed}_{name}"], form) for seed in seeds)

        lines.append(
            f"| {row['spread']:g} | {'on' if row['noise'] else 'off'} | {row['arm']} | {row['planned']} "
            f"| {row['collision_rate']:.1%} [{row['collision_low']:.1%}, {row['collision_high']:.1%}] "
            f"| {each('collision_rate', '.0%')} "
            f"| {row['ttc_p5_s']:.2f} [{row['ttc_p5_low']:.2f}, {row['ttc_p5_high']:.2f}] | {each('ttc_p5_s', '.2f')} "
            f"| {row['cost_ratio_median']:.3f} [{row['cost_ratio_low']:.3f}, {row['cost_ratio_high']:.3f}] "
            f"| {each('cost_ratio_median', '.3f')} | {row['guard_rate']:.0%} |"
        )
    (out / "seeds.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def plots(results: list[dict], rows: list[dict], out: Path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, noise in zip(axes, (False, True), strict=True):
        for spread in sorted({r["spread"] for r in results}):
            ttc = np.sort(
                [
                    _ttc(r, "selected")
                    for r in results
                    if r["spread"] == spread and r["noise"] == noise and "selected" in r
                ]
            )
            if ttc.size:
                ax.step(
                    np.minimum(ttc, 20.0),
                    np.arange(1, ttc.size + 1) / ttc.size,
                    where="post",
                    label=f"spread {spread:g}",
                )
        ax.set(xlabel="min TTC of the run (s; never closing shown at 20)", title=f"noise {'on' if noise else 'off'}")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("share of cases")
    axes[0].legend()
    save_figure(fig, out / "ttc_cdf.png")
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for noise, style in ((False, "-o"), (True, "--s")):
        group = [row for row in rows if row["noise"] == noise]
        spreads = [row["spread"] for row in group]
        tag = f"noise {'on' if noise else 'off'}"
        axes[0].plot(spreads, [row["selected_collision_rate"] for row in group], style, label=f"selected, {tag}")
        axes[0].plot(
            spreads, [row["baseline_collision_rate"] for row in group], style, alpha=0.5, label=f"baseline, {tag}"
        )
        axes[1].plot(spreads, [row["selected_hard_braking_rate"] for row in group], style, label=tag)
        axes[2].plot(spreads, [row["realised_gain_median"] for row in group], style, label=f"realised, {tag}")
        axes[2].plot(
            spreads, [row["predicted_gain_median"] for row in group], style, alpha=0.5, label=f"predicted, {tag}"
        )
    for ax, ylabel in zip(
        axes, ("collision rate", "hard-braking rate (selected)", "gain over baseline (%)"), strict=True
    ):
        ax.set(xlabel="driver spread multiplier", ylabel=ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    save_figure(fig, out / "degradation.png")
