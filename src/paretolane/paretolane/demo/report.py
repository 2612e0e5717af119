"""The demo's report: each run summarised, report.json and report.md, the plots."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from rsu_planner.quintic import evaluate as polyval
from vehicle_sim.metrics.safety import guard_summary, run_safety, ssm_text
from vehicle_sim.scenario import ROLE_HV
from vehicle_sim.wall_clock import SIMULATOR_PHASES

from paretolane.config.inputs import Inputs
from paretolane.config.modes import DEFAULT_MODE
from paretolane.graph.launch import GraphRun
from paretolane.recording.replay import reproduce_plan
from paretolane.recording.runlog import read_run, realised_costs
from paretolane.report.plots import av_lc_plot, front_plot, trajectories_plot


def summarise(name: str, run: GraphRun, settings: dict, drivers: dict, config: dict | None = None) -> dict:
    log = read_run(run.mcap)
    plan = log.plan
    replans = [p.action for p in log.plans[1:] if getattr(p, "action", "")]
    entry = {
        "mcap": run.mcap.name,
        "replans": {action: replans.count(action) for action in sorted(set(replans))},
        "safety": run_safety(log, drivers, plan.t0 if plan is not None else log.t[0]),
        "onboard_layer": guard_summary(log),
        "graph_wall_time_s": run.wall_time,
        "messages": log.counts,
        "simulator_wall_time_by_phase_s": run.timing["seconds"],
    }
    if plan is None or plan.status != 0:
        entry["status"] = "no feasible plan" if plan is not None else "no plan recorded"
        entry["reason"] = plan.reason if plan is not None else ""
        return entry
    horizon = settings["decisions"]["wait"][1] + settings["decisions"]["duration"][1] + settings["settle_time"]
    # each vehicle's desired speed from its recorded role and the class parameters
    desired = {
        int(v): drivers["hv" if role == ROLE_HV else "av"]["desired_speed"]
        for v, role in zip(log.ids, log.roles, strict=True)
    }
    costs = realised_costs(log, settings, drivers["av"]["desired_speed"], desired, plan.t0, plan.t0 + horizon)
    i = log.column(0)
    during = (log.t >= plan.t_start - 1e-9) & (log.t <= plan.t_end + 1e-9)
    tau = log.t[during] - plan.t_start
    lateral = log.y_front[during, i] - polyval(np.array(plan.y_coeffs), tau)
    longitudinal = log.x_front[during, i] - polyval(np.array(plan.x_coeffs), tau)
    sim_span = log.t[-1] - log.t[0]
    wall_span = log.wall[-1] - log.wall[0]
    follower = log.column(int(costs.follower_ids[0]))
    entry.update(
        {
            "status": "OK",
            "plan": {
                "t0": plan.t0,
                "t_start": plan.t_start,
                "t_end": plan.t_end,
                "wait": plan.wait,
                "duration": plan.duration,
                "v_end": plan.v_end,
                "distance": plan.distance,
                "x_coeffs": list(plan.x_coeffs),
                "y_coeffs": list(plan.y_coeffs),
                "planner_wall_time_s": plan.planner_wall_time,
                "evaluations": plan.evaluations,
            },
            "predicted": {"j_lc": plan.j_lc, "j_tf": plan.j_tf, "total": plan.j_lc + plan.j_tf},
            "predicted_braking_m_s2": predicted_braking_of(run.mcap, config, drivers, settings),
            "realised": {"j_lc": costs.j_lc, "j_tf": costs.j_tf, "total": costs.j_lc + costs.j_tf},
            "tracking": {
                "lateral_rms_m": float(np.sqrt(np.mean(lateral**2))),
                "lateral_max_m": float(np.max(np.abs(lateral))),
                "longitudinal_max_m": float(np.max(np.abs(longitudinal))),
            },
            "real_time_factor": {
                "overall": sim_span / max(wall_span, 1e-9),
                "excluding_planning": sim_span / max(wall_span - plan.planner_wall_time, 1e-9),
            },
            "first_follower": {
                "id": int(costs.follower_ids[0]),
                "min_net_gap_m": float(costs.first_follower_gap.min()),
                "min_speed_m_s": float(log.v[:, follower].min()),
            },
        }
    )
    entry["_log"], entry["_costs"] = log, costs
    return entry


def predicted_braking_of(mcap: Path, config: dict | None, drivers: dict, settings: dict) -> dict[str, float]:
    """Each follower's hardest braking as the RSU predicted it for the recorded plan (re-derived from
    the log as `replay --check` does, in the world `config` names); {} without a config."""
    if config is None:
        return {}
    check = reproduce_plan(mcap, Inputs(config, drivers, settings))
    return {str(v): a for v, a in getattr(check, "predicted_braking", {}).items()}


def predicted_text(result: dict, vehicle: int) -> str:
    """The RSU's predicted hardest braking of `vehicle` for the run's plan, or '-' without one."""
    value = result.get("predicted_braking_m_s2", {}).get(str(vehicle))
    return "-" if value is None else f"{value:.2f}"


def write_report(folder: Path, results: dict, scenario_name: str) -> None:
    sel, base = results["selected"], results["baseline"]
    if sel.get("status") == "OK" and base.get("status") == "OK":
        results["improvement_percent"] = {
            "predicted": 100 * (base["predicted"]["total"] - sel["predicted"]["total"]) / base["predicted"]["total"],
            "realised": 100 * (base["realised"]["total"] - sel["realised"]["total"]) / base["realised"]["total"],
        }
    public = {
        k: ({kk: vv for kk, vv in v.items() if not kk.startswith("_")} if isinstance(v, dict) else v)
        for k, v in results.items()
    }
    (folder / "report.json").write_text(json.dumps(public, indent=2, default=float))
    lines = [
        f"# ParetoLane demo: {scenario_name} ({results.get('mode', DEFAULT_MODE)} mode, "
        f"{results.get('backend', 'builtin')} traffic)",
        "",
        f"Run at {results['started']} on ROS_DOMAIN_ID {results['domain_id']}.",
        "",
    ]
    if "improvement_percent" in results:
        imp = results["improvement_percent"]
        lines += [
            f"Total cost reduction of the selected plan over the baseline: predicted {imp['predicted']:.2f} %, "
            f"realised in closed loop {imp['realised']:.2f} %.",
            "",
        ]
    lines += ["| | selected (min norm) | baseline (leftmost) |", "|---|---|---|"]

    def row(label, get):
        cells = []
        for r in (sel, base):
            try:
                cells.append(get(r))
            except (KeyError, TypeError):
                cells.append("-")
        lines.append(f"| {label} | {cells[0]} | {cells[1]} |")

    row("status", lambda r: r["status"])
    row("t_start, t_end (s)", lambda r: f"{r['plan']['t_start']:.1f}, {r['plan']['t_end']:.1f}")
    row("duration (s), final speed (m/s)", lambda r: f"{r['plan']['duration']:.1f}, {r['plan']['v_end']:.1f}")
    row("predicted J_LC, J_TF, total", lambda r: "{j_lc:.3f}, {j_tf:.3f}, {total:.3f}".format(**r["predicted"]))
    row("realised J_LC, J_TF, total", lambda r: "{j_lc:.3f}, {j_tf:.3f}, {total:.3f}".format(**r["realised"]))
    row(
        "lateral tracking error RMS / max (m)",
        lambda r: f"{r['tracking']['lateral_rms_m']:.4f} / {r['tracking']['lateral_max_m']:.4f}",
    )
    row(
        "planner wall time (s), evaluations",
        lambda r: f"{r['plan']['planner_wall_time_s']:.2f}, {r['plan']['evaluations']}",
    )
    row(
        "real-time factor overall / without planning",
        lambda r: f"{r['real_time_factor']['overall']:.1f} / {r['real_time_factor']['excluding_planning']:.1f}",
    )
    row(
        "simulator wall time (s): " + ", ".join(SIMULATOR_PHASES),
        lambda r: ", ".join(f"{r['simulator_wall_time_by_phase_s'].get(phase, 0.0):.2f}" for phase in SIMULATOR_PHASES),
    )
    row(
        "first follower: smallest net gap to its leader (m), lowest speed (m/s)",
        lambda r: f"{r['first_follower']['min_net_gap_m']:.2f}, {r['first_follower']['min_speed_m_s']:.2f}",
    )
    ids = list(sel.get("safety", {}).get("followers", {}))
    for vehicle in ids[: results["followers_listed"]]:  # the planner's m followers, one row each
        row(
            f"follower {vehicle}: min acceleration (m/s^2) realised / predicted, max abs jerk (m/s^3)",
            lambda r, v=vehicle: "{min_accel_m_s2:.2f} / {predicted}, {max_abs_jerk_m_s3:.1f}".format(
                **r["safety"]["followers"][v], predicted=predicted_text(r, v)
            ),
        )
    row("every follower: min acceleration (m/s^2)", lambda r: f"{r['safety']['min_follower_accel_m_s2']:.2f}")
    row("min TTC (s) [pair], max DRAC (m/s^2), min net gap (m), cut-in PET (s)", lambda r: ssm_text(r["safety"]))
    row(
        "hard / emergency braking events, collisions",
        lambda r: "{hard_braking_events} / {emergency_braking_events}, {collisions}".format(**r["safety"]),
    )
    row("onboard safety layer (vehicle_sim.onboard_guard)", lambda r: r["onboard_layer"])
    for name, entry in (("selected", sel), ("baseline", base)):
        for text in entry.get("safety", {}).get("events", []):
            lines.append(f"- {name}: {text}")
    lines += receding_report(results.get("receding"))
    lines += [
        "",
        "Plots: front.png (Fig. 9a), trajectories.png (Fig. 9b-d), av_lc.png (Fig. 10), and *_baseline.png; "
        "trajectories_receding.png.",
        "",
    ]
    (folder / "report.md").write_text("\n".join(lines))


def receding_report(entry: dict | None) -> list[str]:
    """The receding-horizon run's section of report.md."""
    if not entry or "safety" not in entry:
        return []
    once = entry.get("plan_once_offline")
    rh = entry["safety"]

    def figures(s):
        if s is None:
            return "-", "-", "-"
        ttc = "-" if s["min_ttc_s"] is None else f"{s['min_ttc_s']:.2f}"
        gap = "-" if s["min_net_gap_m"] is None else f"{s['min_net_gap_m']:.2f}"
        return str(s["collisions"]), ttc, gap

    a, b = figures(once), figures(rh)
    replans = ", ".join(f"{k} {v}" for k, v in entry.get("replans", {}).items()) or "-"
    return [
        "",
        f"## Receding horizon: vehicle 10 brakes at 6 m/s^2 one second into the lane change ({entry['mcap']})",
        "",
        "| | plan once (offline closed loop, same fault) | receding horizon, every 0.5 s (node graph) |",
        "|---|---|---|",
        f"| collisions | {a[0]} | {b[0]} |",
        f"| min TTC (s) | {a[1]} | {b[1]} |",
        f"| min net gap (m) | {a[2]} | {b[2]} |",
        f"| replans by decision | - | {replans} |",
        f"| onboard safety layer | - | {entry.get('onboard_layer', '-')} |",
    ]


def finish(args, folder, results, config) -> int:
    """Plots, report.json and report.md of both runs; the demo's exit status."""
    receding = results.get("receding", {})
    if receding.get("status") == "OK":
        trajectories_plot(
            receding["_log"],
            folder / "trajectories_receding.png",
            f"{config['name']}: receding horizon, vehicle 10 brakes one second into the lane change",
            receding["safety"]["marks"],
        )
    for name in ("selected", "baseline"):
        entry = results[name]
        if entry.get("status") != "OK":
            continue
        log, costs = entry["_log"], entry["_costs"]
        suffix = "" if name == "selected" else "_baseline"
        if log.front is not None and len(log.front.j_lc):
            front = np.column_stack([log.front.j_lc, log.front.j_tf])
            sel = front[log.front.selected_index] if log.front.selected_index >= 0 else None
            base = front[log.front.baseline_index] if log.front.baseline_index >= 0 else None
            front_plot(
                front,
                tuple(sel) if sel is not None else None,
                tuple(base) if base is not None else None,
                folder / f"front{suffix}.png",
                f"{config['name']}: Pareto front ({name} run)",
            )
        trajectories_plot(
            log,
            folder / f"trajectories{suffix}.png",
            f"{config['name']}: {name} plan, closed loop ({args.mode} mode)",
            entry["safety"]["marks"],
        )
        av_lc_plot(log, costs, folder / f"av_lc{suffix}.png", f"AV_LC and costs per vehicle ({name} plan)")
    write_report(folder, results, config["name"])
    print((folder / "report.md").read_text())
    print(f"wrote {folder} (runs/latest)")
    return 0
