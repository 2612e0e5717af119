"""`experiment faults --sweep`: two faults over a grid, every arm, with the onboard layer.

- `leader_brakes`: vehicle 10 (ahead of the gap) brakes at `decel` from `onset` after the
  first plan's t_start for `duration` (`STANDSTILL`: until it stands), then holds its speed;
- `stopped_ahead`: a broken-down car appears standing in the target lane ahead of the gap,
  `onset` after t_start, `gap` m ahead of AV_LC;
- `origin_leader_brakes`: no standing cars; the vehicle `gap` m ahead of AV_LC in its own
  lane brakes as `leader_brakes`' does, while AV_LC may still be in that lane (`vehicle_sim.faults`).

Each case runs the arms of `experiments.faults` (plan once holding its lane, plan once then
car following, receding horizon) in the offline closed loop, whose tracker applies the
onboard safety layer (`vehicle_sim.onboard_guard`). A case counts as avoidable when a reference
driver in AV_LC's place at the onset, who holds its speed for REACTION s and then brakes at
REFERENCE_DECEL to a stop, keeps a positive net gap to the vehicle ahead (`reference_avoids`);
otherwise contact was unavoidable for such a driver and the case is reported apart.
Collisions are counted once per pair, as `vehicle_sim.metrics.safety.collision_pairs` counts them;
`av_lc_collisions` are the pairs AV_LC is one of.
"""

from __future__ import annotations

import itertools

import numpy as np
from mpc_tracker.settings import load_mpc_settings
from vehicle_sim.faults import origin_leader_id, standing_car_id
from vehicle_sim.metrics.safety import collision_pairs

from paretolane.experiments.common import write_csv
from paretolane.experiments.executors import run_tasks
from paretolane.experiments.fault_case import REPLAN_INTERVAL, fault_case
from paretolane.offline.closed_loop import closed_loop_run, receding_run

STANDSTILL = 60.0  # s of braking: until it stands
# per fault: its parameters' names and values; --quick: the corners
GRIDS = {
    "leader_brakes": (("decel", "onset", "duration"),
                      ((3.0, 4.5, 6.0, 7.5, 9.0), (0.0, 0.5, 1.0, 1.5, 2.0, 2.5), (1.0, 2.0, 4.0, STANDSTILL))),
    "stopped_ahead": (("gap", "onset"), ((20.0, 30.0, 45.0, 60.0, 75.0, 90.0), (0.0, 0.5, 1.0, 1.5, 2.0, 2.5))),
    "origin_leader_brakes": (("gap", "decel", "onset", "duration"),
                             ((10.0, 20.0, 30.0), (3.0, 6.0, 9.0), (0.0, 1.0, 2.0), (1.0, STANDSTILL))),
}  # fmt: skip
QUICK = {
    "leader_brakes": ((6.0, 9.0), (0.0, 2.5), (1.0, STANDSTILL)),
    "stopped_ahead": ((30.0, 75.0), (0.0, 2.5)),
    "origin_leader_brakes": ((10.0, 30.0), (9.0,), (0.0,), (STANDSTILL,)),
}
REACTION, REFERENCE_DECEL = 0.5, 6.0  # s, m/s^2: the reference driver of `reference_avoids`
ARMS = ("plan_once", "plan_once_follow", "receding")
HEADER = ["fault", "case", "avoidable", "arm", "collisions", "av_lc_collisions", "min_av_lc_accel_m_s2",
          "guard_steps", "min_gap_ahead_m"]  # fmt: skip


def reference_avoids(gap: float, v: float, v_leader: float, decel: float, duration: float, dt: float = 0.01) -> bool:
    """Whether a driver `gap` m behind the leader (net) at speed v, who holds v for REACTION s and
    then brakes at REFERENCE_DECEL to a stop, keeps a positive gap while the leader (at v_leader)
    brakes at `decel` for `duration` s and then holds its speed (exact to dt in time)."""
    t = np.arange(0.0, 60.0, dt)
    leader = np.maximum(v_leader - decel * np.minimum(t, duration), 0.0)
    own = np.maximum(v - REFERENCE_DECEL * np.maximum(t - REACTION, 0.0), 0.0)
    closing = np.concatenate([[0.0], np.cumsum(0.5 * ((own - leader)[1:] + (own - leader)[:-1]) * dt)])
    return bool(np.min(gap - closing) > 0.0)


def sweep_grid(quick: bool) -> list[tuple[str, dict]]:
    """(fault, its parameters) of every case."""
    cases = []
    for fault, (names, values) in GRIDS.items():
        for combination in itertools.product(*(QUICK[fault] if quick else values)):
            cases.append((fault, dict(zip(names, combination, strict=True))))
    return cases


def fault_keys(fault: str, case: dict) -> dict:
    """The scenario's `fault:` keys of one case."""
    if fault == "stopped_ahead":
        return {"stopped_gap": case["gap"], "stopped_after": case["onset"]}
    braking = {"brake_decel": case["decel"], "brake_after": case["onset"], "brake_duration": case["duration"]}
    return {**braking, "origin_gap": case["gap"]} if fault == "origin_leader_brakes" else braking


def describe(fault: str, case: dict) -> str:
    if fault == "stopped_ahead":
        return f"{case['gap']:g} m ahead from {case['onset']:g} s"
    braking = f"{case['decel']:g} m/s^2 from {case['onset']:g} s for {case['duration']:g} s"
    return f"{case['gap']:g} m ahead, {braking}" if fault == "origin_leader_brakes" else braking


def sweep_case(task: dict) -> dict:
    """Every arm on one case: a row each, with whether the case was avoidable."""
    fault, case = task["case"]
    config = {**task["config"], "fault": {**task["config"]["fault"], **fault_keys(fault, case)}}
    drivers, settings, mpc = task["drivers"], task["settings"], task["mpc"]
    config, scene, state, result, t_end, arm = fault_case(fault, config, drivers, settings)
    logs = {}
    if result.selected is not None:
        for name, follow in (("plan_once", False), ("plan_once_follow", True)):
            logs[name] = closed_loop_run(scene, config, state, result.selected.decisions, mpc, t_end, arm, follow)
    receding = {**settings, "replan": {**settings["replan"], "interval": REPLAN_INTERVAL}}
    logs["receding"] = receding_run(scene, config, receding, mpc, t_end, arm, result)[0]
    first = next(iter(logs.values()))  # the plan-once arm: before the fault, every arm moves the same
    if fault == "stopped_ahead":
        ahead_id = standing_car_id(len(scene.target_lane))
    elif fault == "origin_leader_brakes":
        ahead_id = origin_leader_id(len(scene.target_lane))
    else:  # the vehicle ahead of the gap
        ahead_id = scene.ids[scene.leader[scene.follower]]
    i, ahead = first.column(0), first.column(int(ahead_id))
    k = int(np.argmin(np.abs(first.t - (first.plan.t_start + case["onset"])))) + (fault == "stopped_ahead")
    gap = first.x_front[k, ahead] - first.length[ahead] - first.x_front[k, i]
    decel, duration = (case["decel"], case["duration"]) if "decel" in case else (0.0, 0.0)
    avoidable = reference_avoids(float(gap), float(first.v[k, i]), float(first.v[k, ahead]), decel, duration)
    rows = []
    for name, log in logs.items():
        pairs = collision_pairs(log)
        gaps = log.x_front[:, ahead] - log.length[ahead] - log.x_front[:, i]
        there = (log.x_front[:, ahead] > log.x_front[:, i]) & (log.t >= log.t[k] - 1e-9)
        rows.append(
            [fault, describe(fault, case), avoidable, name, len(pairs), sum(0 in p[1:] for p in pairs),
             f"{np.nanmin(log.a[:, i]):.2f}", len(log.guard), f"{np.min(gaps[there]):.2f}" if there.any() else ""]
        )  # fmt: skip
    return {"rows": rows}


def sweep_table(rows: list[list]) -> list[str]:
    """Per fault and arm: cases, avoidable ones, collisions in them (AV_LC's), unavoidable ones and theirs."""
    lines = [
        "| fault | arm | cases | avoidable | collisions (avoidable) | AV_LC's (avoidable) | unavoidable | "
        "collisions (unavoidable) | AV_LC's (unavoidable) | hardest AV_LC braking (m/s^2) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for fault in GRIDS:
        for arm in ARMS:
            mine = [r for r in rows if r[0] == fault and r[3] == arm]
            if not mine:
                continue
            good, bad = [r for r in mine if r[2]], [r for r in mine if not r[2]]
            lines.append(
                f"| {fault} | {arm} | {len(mine)} | {len(good)} | {sum(r[4] for r in good)} | "
                f"{sum(r[5] for r in good)} | {len(bad)} | {sum(r[4] for r in bad)} | {sum(r[5] for r in bad)} | "
                f"{min(float(r[6]) for r in mine):.2f} |"
            )
    return lines


def faults_sweep(args, inputs, out) -> int:
    mpc = load_mpc_settings()
    base = {"config": inputs.scenario, "drivers": inputs.drivers, "settings": inputs.planner, "mpc": mpc}
    tasks = [{**base, "case": case, "id": f"{case[0]}: {describe(*case)}"} for case in sweep_grid(args.quick)]
    results = run_tasks(sweep_case, tasks, args.executor, args.jobs, args.address)
    rows = [row for result in results for row in result["rows"]]
    write_csv(out / "sweep.csv", HEADER, rows)
    table = sweep_table(rows)
    losing = [f"{r[0]} {r[1]} ({r[3]})" for r in rows if r[2] and r[5]]
    grids = "; ".join(
        f"{fault}: " + ", ".join(f"{name} {list(values)}" for name, values in zip(*GRIDS[fault], strict=True))
        for fault in GRIDS
    )
    lines = [
        "# Faults over a grid, every arm, the onboard safety layer on",
        "",
        f"{grids} (onsets in s after t_start; a duration of {STANDSTILL:g} s: to a standstill). Avoidable: a "
        f"driver in AV_LC's place reacting after {REACTION:g} s at {REFERENCE_DECEL:g} m/s^2 stops short.",
        "",
        *table,
        "",
        "Avoidable cases with an AV_LC collision: " + (", ".join(losing) or "none"),
    ]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(table))
    return 0
