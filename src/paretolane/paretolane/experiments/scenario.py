"""§V.B: the front, the tangent circle, selected vs leftmost, trajectories and costs (Fig. 9-10)."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from rsu_planner.planner import plan
from rsu_planner.state import planning_state
from rsu_planner.trajectory import lane_change_motion
from vehicle_sim.metrics.safety import safety_line
from vehicle_sim.scenario import build_scene

from paretolane.experiments.common import (
    PAPER_V_B,
    offline_run,
    plan_safety,
    write_csv,
    write_summary,
)
from paretolane.recording.runlog import realised_costs
from paretolane.report.plots import av_lc_plot, front_plot, trajectories_plot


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
    write_summary(out, "\n".join(lines))
    print(f"[scenario] done in {time.monotonic() - started:.1f} s")
    return 0
