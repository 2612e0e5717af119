"""`experiment faults --sweep`: the leader-brakes fault over a grid, every arm, with the onboard layer.

Vehicle 10 (ahead of the gap) brakes at `decel` from `onset` after the first plan's t_start
for `duration` (`STANDSTILL`: until it stands), then holds its speed (`vehicle_sim.faults`).
Each case runs the arms of `experiments.faults` (plan once holding its lane, plan once then
car following, receding horizon) in the offline closed loop, whose tracker applies the
onboard safety layer (`mpc_tracker.guard`). A case counts as avoidable when a reference
driver in AV_LC's place at the onset, who holds its speed for REACTION s and then brakes at
REFERENCE_DECEL to a stop, keeps a positive net gap to vehicle 10 (`reference_avoids`);
otherwise contact was unavoidable for such a driver and the case is reported apart.
Collisions are counted once per pair, as `paretolane.safety.collision_pairs` counts them;
`av_lc_collisions` are the pairs AV_LC is one of.
"""

from __future__ import annotations

import itertools

import numpy as np
from mpc_tracker.settings import load_mpc_settings

from paretolane.closed_loop import closed_loop_run, receding_run
from paretolane.experiments.common import write_csv
from paretolane.experiments.executors import run_tasks
from paretolane.experiments.faults import REPLAN_INTERVAL, fault_case
from paretolane.safety import collision_pairs

DECELS = (3.0, 4.5, 6.0, 7.5, 9.0)  # m/s^2
ONSETS = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5)  # s after t_start
DURATIONS = (1.0, 2.0, 4.0, 60.0)  # s; the last one: until it stands
STANDSTILL = 60.0
QUICK = ((6.0, 9.0), (0.0, 2.5), (1.0, STANDSTILL))  # --quick: the corners of the grid
REACTION, REFERENCE_DECEL = 0.5, 6.0  # s, m/s^2: the reference driver of `reference_avoids`
ARMS = ("plan_once", "plan_once_follow", "receding")
HEADER = ["decel_m_s2", "onset_s", "duration_s", "avoidable", "arm", "collisions", "av_lc_collisions",
          "min_av_lc_accel_m_s2", "guard_steps", "min_gap_to_leader_m"]  # fmt: skip


def reference_avoids(gap: float, v: float, v_leader: float, decel: float, duration: float, dt: float = 0.01) -> bool:
    """Whether a driver `gap` m behind the leader (net) at speed v, who holds v for REACTION s and
    then brakes at REFERENCE_DECEL to a stop, keeps a positive gap while the leader (at v_leader)
    brakes at `decel` for `duration` s and then holds its speed (exact to dt in time)."""
    t = np.arange(0.0, 60.0, dt)
    leader = np.maximum(v_leader - decel * np.minimum(t, duration), 0.0)
    own = np.maximum(v - REFERENCE_DECEL * np.maximum(t - REACTION, 0.0), 0.0)
    closing = np.concatenate([[0.0], np.cumsum(0.5 * ((own - leader)[1:] + (own - leader)[:-1]) * dt)])
    return bool(np.min(gap - closing) > 0.0)


def sweep_grid(quick: bool) -> list[tuple[float, float, float]]:
    decels, onsets, durations = QUICK if quick else (DECELS, ONSETS, DURATIONS)
    return list(itertools.product(decels, onsets, durations))


def sweep_case(task: dict) -> dict:
    """Every arm on one (decel, onset, duration): a row each, plus whether the case was avoidable."""
    decel, onset, duration = task["case"]
    fault = {"brake_decel": decel, "brake_after": onset, "brake_duration": duration}
    config = {**task["config"], "fault": {**task["config"]["fault"], **fault}}
    drivers, settings, mpc = task["drivers"], task["settings"], task["mpc"]
    config, scene, state, result, t_end, arm = fault_case("leader_brakes", config, drivers, settings)
    logs = {}
    if result.selected is not None:
        for name, follow in (("plan_once", False), ("plan_once_follow", True)):
            logs[name] = closed_loop_run(scene, config, state, result.selected.decisions, mpc, t_end, arm, follow)
    receding = {**settings, "replan": {**settings["replan"], "interval": REPLAN_INTERVAL}}
    logs["receding"] = receding_run(scene, config, receding, mpc, t_end, arm, result)[0]
    any_log = next(iter(logs.values()))
    i, leader = any_log.column(0), any_log.column(int(scene.ids[scene.leader[scene.follower]]))
    k = int(np.argmin(np.abs(any_log.t - (any_log.plan.t_start + onset))))  # the same in every arm: before the fault
    gap = any_log.x_front[k, leader] - any_log.length[leader] - any_log.x_front[k, i]
    avoidable = reference_avoids(float(gap), float(any_log.v[k, i]), float(any_log.v[k, leader]), decel, duration)
    rows = []
    for name, log in logs.items():
        pairs = collision_pairs(log)
        gaps = log.x_front[:, leader] - log.length[leader] - log.x_front[:, i]
        ahead = log.x_front[:, leader] > log.x_front[:, i]
        rows.append(
            [decel, onset, duration, avoidable, name, len(pairs), sum(0 in p[1:] for p in pairs),
             f"{np.nanmin(log.a[:, i]):.2f}", len(log.guard), f"{np.min(gaps[ahead]):.2f}"]
        )  # fmt: skip
    return {"rows": rows}


def sweep_table(rows: list[list]) -> list[str]:
    """Per arm: cases, avoidable ones, collisions in them (AV_LC's), unavoidable ones and theirs."""
    lines = [
        "| arm | cases | avoidable | collisions (avoidable) | AV_LC's (avoidable) | unavoidable | "
        "collisions (unavoidable) | hardest AV_LC braking (m/s^2) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for arm in ARMS:
        mine = [r for r in rows if r[4] == arm]
        if not mine:
            continue
        good, bad = [r for r in mine if r[3]], [r for r in mine if not r[3]]
        lines.append(
            f"| {arm} | {len(mine)} | {len(good)} | {sum(r[5] for r in good)} | {sum(r[6] for r in good)} | "
            f"{len(bad)} | {sum(r[5] for r in bad)} | {min(float(r[7]) for r in mine):.2f} |"
        )
    return lines


def _case(row: list) -> str:
    return f"{row[4]} {row[0]:g} m/s^2 from {row[1]:g} s for {row[2]:g} s"


def faults_sweep(args, inputs, out) -> int:
    mpc = load_mpc_settings()
    base = {"config": inputs.scenario, "drivers": inputs.drivers, "settings": inputs.planner, "mpc": mpc}
    tasks = [{**base, "case": case, "id": f"{case[0]:g} m/s^2 from {case[1]:g} s for {case[2]:g} s"}
             for case in sweep_grid(args.quick)]  # fmt: skip
    results = run_tasks(sweep_case, tasks, args.executor, args.jobs, args.address)
    rows = [row for result in results for row in result["rows"]]
    write_csv(out / "sweep.csv", HEADER, rows)
    table = sweep_table(rows)
    losing = [r for r in rows if r[3] and r[6]]
    lines = [
        "# Faults: vehicle 10 brakes, over a grid (onboard safety layer on)",
        "",
        f"decelerations {sorted({r[0] for r in rows})} m/s^2, onsets {sorted({r[1] for r in rows})} s after "
        f"t_start, durations {sorted({r[2] for r in rows})} s ({STANDSTILL:g}: to a standstill); avoidable: a "
        f"driver reacting after {REACTION:g} s at {REFERENCE_DECEL:g} m/s^2 stops short.",
        "",
        *table,
        "",
        "Avoidable cases with an AV_LC collision: " + (", ".join(_case(r) for r in losing) or "none"),
    ]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(table))
    return 0
