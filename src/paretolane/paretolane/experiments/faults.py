"""`experiment faults`: deterministic faults on the paper's scenario, plan-once RSU against receding horizon.

Each fault (`vehicle_sim.faults`, the scenario's `fault:`; its parameters from the scenario
file) makes the world differ from what the RSU predicts at t0 in one way: vehicle 10 brakes
hard one second into the lane change (`leader_brakes`), vehicle 11 drives faster and closer
than its class (`aggressive_follower`), or a vehicle not in the state at t0 enters the
target lane behind vehicle 11 at 35 m/s (`upstream_joiner`), a broken-down car appears
ahead of the gap (`stopped_ahead`), or, with no standing cars, the vehicle ahead of AV_LC in
its own lane brakes (`origin_leader_brakes`).

Every arm starts from the same first plan (the plan-once RSU's) and runs the offline closed
loop (simulator step, MPC, bicycle): `plan_once` tracks it and then holds its lane and final
speed (what the node graph does today); `plan_once_follow` follows the vehicle ahead on IDM
after t_end; `receding` replans every 0.5 s (`replan.*`), switching, cancelling or aborting by
the RSS check, and follows on IDM after t_end. Reported per run: the
collisions, min TTC and min net gap of every pair from t0, the hardest braking, and the
receding RSU's replans, switches, cancels and aborts.
"""

from __future__ import annotations

import numpy as np
from lc_ros.config_io import ConfigError
from mpc_tracker.settings import load_mpc_settings
from rsu_planner.receding import ABORT, BRAKE, CANCEL, SWITCH
from vehicle_sim.faults import FAULT_KINDS
from vehicle_sim.metrics.safety import run_safety
from vehicle_sim.scenario import ROLE_OBSTACLE

from paretolane.experiments.common import write_csv
from paretolane.experiments.fault_case import REPLAN_INTERVAL, fault_case
from paretolane.experiments.fault_link import faults_link
from paretolane.experiments.fault_sweep import faults_sweep
from paretolane.offline.closed_loop import closed_loop_run, receding_run

FAULTS = [kind for kind in FAULT_KINDS if kind != "none"]


HEADER = ["fault", "arm", "collisions", "min_ttc_s", "min_net_gap_m", "min_accel_m_s2", "replans", "switches",
          "cancels", "aborts", "brakes", "replan_p50_ms"]  # fmt: skip


def run_fault(name: str, config: dict, drivers: dict, settings: dict, mpc: dict) -> list[list]:
    """Every arm on one fault (the scenario's `fault:` with this kind): a CSV row each."""
    config, scene, state, result, t_end, arm = fault_case(name, config, drivers, settings)
    rows = []
    if result.selected is not None:
        for arm_name, follow in (("plan_once", False), ("plan_once_follow", True)):
            log = closed_loop_run(scene, config, state, result.selected.decisions, mpc, t_end, arm, follow)
            rows.append([name, arm_name, *_measures(log, drivers, state.t0), 0, 0, 0, 0, 0, ""])
    receding = {**settings, "replan": {**settings["replan"], "interval": REPLAN_INTERVAL}}
    log, planner = receding_run(scene, config, receding, mpc, t_end, arm)
    actions = [d.action for d in planner.log]
    walls = [d.wall_time * 1e3 for d in planner.log[1:] if d.result is not None]
    rows.append(
        [name, "receding", *_measures(log, drivers, state.t0), len(walls), actions.count(SWITCH),
         actions.count(CANCEL), actions.count(ABORT), actions.count(BRAKE), f"{np.median(walls):.0f}" if walls else ""]
    )  # fmt: skip
    return rows


def _measures(log, drivers: dict, t0: float) -> list:
    safety = run_safety(log, drivers, t0)
    moving = log.roles != ROLE_OBSTACLE
    ttc, gap = safety["min_ttc_s"], safety["min_net_gap_m"]
    return [
        safety["collisions"],
        "" if ttc is None else f"{ttc:.2f}",
        "" if gap is None else f"{gap:.2f}",
        f"{log.a[:, moving].min():.2f}",
    ]


def faults_experiment(args, inputs, out) -> int:
    if args.sweep and args.link:
        raise ConfigError("experiment faults: --sweep and --link are two campaigns; give one")
    if args.sweep:  # every experiment has it (cli.experiment sets the absent options)
        return faults_sweep(args, inputs, out)
    if args.link:
        return faults_link(args, inputs, out)
    mpc = load_mpc_settings()
    rows = []
    for k, name in enumerate(FAULTS):
        print(f"[faults] {k + 1}/{len(FAULTS)} {name}", flush=True)
        rows += run_fault(name, inputs.scenario, inputs.drivers, inputs.planner, mpc)
    write_csv(out / "faults.csv", HEADER, rows)
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    (out / "summary.md").write_text("# Faults: plan once against receding horizon\n\n" + "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0
