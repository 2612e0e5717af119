"""§V.C: both algorithms on the 200-vehicle lane: Table 1, Fig. 11, total travel time."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from rsu_planner.planner import plan
from rsu_planner.state import planning_state
from vehicle_sim.run import run_scene
from vehicle_sim.scenario import build_scene

from paretolane.config.inputs import split_overrides
from paretolane.experiments.common import (
    event_counts,
    prescribed_motion,
    trajectories_safety,
    write_csv,
    write_summary,
)


def macro_experiment(args, inputs, out: Path) -> int:
    """§V.C: both algorithms on the 200-vehicle lane: Table 1, Fig. 11, total travel time."""
    from vehicle_sim.metrics.flow import edie_from_trajectories, rear_travel_time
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
        follow, t_start, motion = prescribed_motion(state, result.selected)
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
        f"| hard / emergency braking events, collisions | {event_counts(e['safety'])} "
        f"| {event_counts(p['safety'])} | - | - |",
        "",
        f"Mode {args.mode}.",
        "",
    ]
    write_summary(out, "\n".join(lines))
    print(f"[macro] done in {time.monotonic() - started:.1f} s")
    return 0
