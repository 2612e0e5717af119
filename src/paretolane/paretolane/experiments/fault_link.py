"""`experiment faults --link`: every fault over a late and lossy RSU link, plan once and receding.

The link (lc_ros.v2x_channel, carried in steps by paretolane.offline.v2x_link) delays each
request and answer by its one-way latency plus an exponential jitter, or loses it. Cells:
latency 0, 50, 100 ms (jitter of mean JITTER from 50 ms on) x independent loss 0, 10, 30 %,
and one cell of outages (100 ms, 30 % lost in bursts of BURST messages); each cell over
SEEDS link seeds (a cell that draws nothing, once). Every fault of `experiment faults` and the
fault-free scene. Both arms over the link, from t0 to HORIZON s past the RSU's own horizon:
plan once (the receding loop with replans off: the first plan, then car following after
t_end) and receding horizon (every REPLAN_INTERVAL). A vehicle without an answer asks again
after vehicle_sim's `replan_interval`. The link's budget is its round trip, 2 (latency + 3
jitter). The RSU plans from its view at a request's stamp (as the graph's planner does); a
first plan whose execution point passed less than the round trip before it arrived is taken
and started at once (further past, refused and asked for again: on the paper's scene a plan
made to start even 0.1 s later is infeasible, its follower braking harder than
follower_decel_max), and a replan's latency is its compute time plus the round trip.

Reported per cell and arm: runs, collisions (each pair once, vehicle_sim.metrics.safety), the
lowest min TTC and the hardest braking of any vehicle over the runs, the realised cost
(J_LC + J_TF from what was driven) relative to the ideal link on the same fault and arm
(mean, 95 % bootstrap interval), lane changes completed, the first plan's delay, messages lost
and stale first plans.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from lc_ros.v2x_channel import ChannelSettings
from mpc_tracker.settings import load_mpc_settings
from vehicle_sim.faults import FAULT_KINDS
from vehicle_sim.metrics.safety import collision_pairs, run_safety
from vehicle_sim.node_parameters import NODE_PARAMETERS
from vehicle_sim.scenario import ROLE_OBSTACLE, TARGET_LANE

from paretolane.experiments.common import write_csv
from paretolane.experiments.executors import run_tasks
from paretolane.experiments.fault_case import REPLAN_INTERVAL, fault_case
from paretolane.experiments.intervals import bootstrap
from paretolane.offline.closed_loop import receding_run
from paretolane.offline.v2x_link import StepLink
from paretolane.recording.runlog import realised_costs

LATENCIES = (0.0, 0.05, 0.1)  # s, one way
LOSSES = (0.0, 0.1, 0.3)  # share of messages lost, independently
JITTER = 0.01  # s, mean of the exponential jitter past a latency of 0
BURST = 5.0  # messages: the outage cell's mean run of losses
SEEDS = (1, 2, 3, 4, 5)  # link seeds per cell
QUICK_SEEDS = (1,)
HORIZON = 5.0  # s past the RSU's horizon: room for a lane change asked for again
RETRY = NODE_PARAMETERS["replan_interval"].default  # s: the simulator's, between requests
ARMS = {"plan_once": 0.0, "receding": REPLAN_INTERVAL}  # replan interval (s)
BOOTSTRAP_SEED = 1
HEADER = ["fault", "link", "seed", "arm", "collisions", "av_lc_collisions", "min_ttc_s", "min_accel_m_s2",
          "realised_cost", "completed", "first_plan_delay_s", "requests", "replans", "lost_up", "lost_down", "stale",
          "repaired", "late", "min_av_lc_accel_m_s2"]  # fmt: skip


def link_cells(quick: bool, channels=()) -> list[ChannelSettings]:
    """The grid's links; --quick: ideal, 100 ms and 100 ms with 30 % lost; `channels` (--channel):
    the ideal link and those instead."""
    if channels:
        return [ChannelSettings(), *(c for c in dict.fromkeys(channels) if not c.ideal)]
    if quick:
        return [ChannelSettings(), ChannelSettings(0.1, JITTER), ChannelSettings(0.1, JITTER, 0.3)]
    cells = [ChannelSettings(latency, JITTER if latency else 0.0, loss) for latency in LATENCIES for loss in LOSSES]
    return [*cells, ChannelSettings(0.1, JITTER, 0.3, BURST)]


def one_way_budget(channel: ChannelSettings) -> float:
    """s a message is budgeted to take one way: the latency and three mean jitters."""
    return channel.latency + 3.0 * channel.jitter


def budgeted(settings: dict, channel: ChannelSettings, dt: float) -> dict:
    """The planner settings of an RSU that knows its link: a replan acts its compute time plus
    the round trip after its state (replan.latency, on the step grid)."""
    latency = math.ceil((settings["replan"]["latency"] + 2.0 * one_way_budget(channel)) / dt - 1e-9) * dt
    return {**settings, "replan": {**settings["replan"], "latency": round(latency, 6)}}


def link_case(task: dict) -> dict:
    """One fault over one link and seed, both arms: a row each."""
    channel = task["channel"]
    settings = budgeted(task["settings"], channel, task["config"]["dt"])
    config, scene, state, result, t_end, arm = fault_case(task["fault"], task["config"], task["drivers"], settings)
    desired = {int(v): float(scene.params.desired_speed[j]) for j, v in enumerate(scene.ids)}
    run = LinkRun(config, task["drivers"], settings, task["settings"]["replan"]["latency"], task["mpc"], desired)
    return {"rows": run.rows(task["fault"], scene, state, result, t_end + HORIZON, arm, channel, task["seed"])}


@dataclass
class LinkRun:
    """Both arms of one scene over one link: `rows` (HEADER's columns), the realised cost with
    the `desired` speeds the RSU's cost uses; `compute` the replan's compute time (s)."""

    config: dict
    drivers: dict
    settings: dict
    compute: float
    mpc: dict
    desired: dict

    def rows(self, label: str, scene, state, result, t_end: float, arm, channel: ChannelSettings, seed: int):
        v0_lc = self.desired[int(scene.ids[scene.av_lc])]
        return [
            self._row(label, name, interval, scene, state, result, t_end, arm, channel, seed, v0_lc)
            for name, interval in ARMS.items()
        ]

    def _row(self, label, name, interval, scene, state, result, t_end, arm, channel, seed, v0_lc) -> list:
        config, drivers, settings, mpc, dt = self.config, self.drivers, self.settings, self.mpc, self.config["dt"]
        arm_settings = {**settings, "replan": {**settings["replan"], "interval": interval}}
        late = 2.0 * one_way_budget(channel) + dt  # the round trip, and the step it is acted on at
        link = StepLink(dt, self.compute, channel, seed, RETRY, late)
        log, _ = receding_run(scene, config, arm_settings, mpc, t_end, arm, result, link)
        safety = run_safety(log, drivers, state.t0)
        costs = realised_costs(log, settings, v0_lc, self.desired, state.t0, t_end)
        moving = log.roles != ROLE_OBSTACLE
        av_lc = int(scene.ids[scene.av_lc])
        i = log.column(av_lc)
        c = link.counts
        delay = "" if c.first_plan_at is None else f"{c.first_plan_at - state.t0:.1f}"
        ttc = safety["min_ttc_s"]
        return [label, channel.label(), seed, name, safety["collisions"],
                sum(av_lc in pair[1:] for pair in collision_pairs(log)), "" if ttc is None else f"{ttc:.3f}",
                f"{log.a[:, moving].min():.2f}", f"{costs.j_lc + costs.j_tf:.6f}",
                int(log.lanes[-1, i] == TARGET_LANE), delay, c.requests, c.replans, c.lost_up, c.lost_down, c.stale,
                c.repaired, c.late, f"{log.a[:, i].min():.2f}"]  # fmt: skip


def link_table(rows: list[list], cells: list[ChannelSettings]) -> list[str]:
    """Per link and arm: the runs' safety, their cost against the ideal link's, what was lost."""
    ideal = {(r[0], r[3]): float(r[8]) for r in rows if r[1] == ChannelSettings().label()}
    lines = [
        "| link (one way) | arm | runs | collisions (AV_LC's) | lowest min TTC (s) | hardest braking, any / AV_LC "
        "(m/s^2) | realised cost / ideal link's: mean [95 % CI], median | lane change done | first plan after (s), "
        "mean / max | lost up / down | stale first plans |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for channel in cells:
        for arm in ARMS:
            mine = [r for r in rows if r[1] == channel.label() and r[3] == arm]
            if not mine:
                continue
            ttcs = [float(r[6]) for r in mine if r[6] != ""]
            ratios = np.array([float(r[8]) / ideal[(r[0], arm)] for r in mine if ideal.get((r[0], arm))])
            low, high = bootstrap(ratios, np.mean, BOOTSTRAP_SEED) if len(ratios) > 1 else (math.nan, math.nan)
            delays = [float(r[10]) for r in mine if r[10] != ""]
            delay = f"{np.mean(delays):.2f} / {max(delays):.1f}" if delays else "-"
            cost = f"{ratios.mean():.2f} [{low:.2f}, {high:.2f}], {np.median(ratios):.2f}" if len(ratios) else "-"
            lines.append(
                f"| {channel.label()} | {arm} | {len(mine)} | {sum(r[4] for r in mine)} ({sum(r[5] for r in mine)}) | "
                f"{f'{min(ttcs):.2f}' if ttcs else '-'} | {min(float(r[7]) for r in mine):.2f} / "
                f"{min(float(r[18]) for r in mine):.2f} | {cost} | "
                f"{sum(r[9] for r in mine)}/{len(mine)} | {delay} | "
                f"{sum(r[13] for r in mine)} / {sum(r[14] for r in mine)} | {sum(r[15] for r in mine)} |"
            )
    return lines


def faults_link(args, inputs, out) -> int:
    mpc = load_mpc_settings()
    base = {"config": inputs.scenario, "drivers": inputs.drivers, "settings": inputs.planner, "mpc": mpc}
    cells, seeds = link_cells(args.quick, args.channels), QUICK_SEEDS if args.quick else SEEDS
    tasks = [
        {**base, "fault": fault, "channel": channel, "seed": seed, "id": f"{fault}, {channel.label()}, seed {seed}"}
        for channel in cells
        for seed in (seeds if channel.jitter or channel.loss else seeds[:1])
        for fault in FAULT_KINDS
    ]
    results = run_tasks(link_case, tasks, args.executor, args.jobs, args.address)
    rows = [row for result in results for row in result["rows"]]
    intro = (
        f"Faults: {', '.join(FAULT_KINDS)}. Links: one-way latency (+ exponential jitter of mean "
        f"{JITTER * 1e3:g} ms), messages lost independently or in bursts; seeds {list(seeds)} per link that "
        f"draws. A vehicle without an answer asks again after {RETRY:g} s. Runs end {HORIZON:g} s past the "
        "RSU's horizon. Realised cost: J_LC + J_TF as driven, over the same run on the ideal link."
    )
    return write_link_outputs(out, rows, cells, "Every fault over a late and lossy RSU link", intro)


def write_link_outputs(out, rows: list[list], cells: list[ChannelSettings], title: str, intro: str) -> int:
    """link.csv and link_summary.md (the table, the runs with a collision); the table printed."""
    write_csv(out / "link.csv", HEADER, rows)
    table = link_table(rows, cells)
    collided = sorted({f"{r[0]} over {r[1]}, seed {r[2]} ({r[3]})" for r in rows if r[4]})
    lines = [f"# {title}, plan once and receding horizon", "", intro, "", *table, "",
             "Runs with a collision: " + ("; ".join(collided) or "none")]  # fmt: skip
    (out / "link_summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(table))
    return 0
