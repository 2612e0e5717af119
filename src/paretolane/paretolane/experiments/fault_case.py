"""One fault on the paper's scenario, set up for every arm: the scene, the plan-once plan, the arm."""

from __future__ import annotations

from rsu_planner.planner import plan
from rsu_planner.state import planning_state
from vehicle_sim.metrics.safety import run_safety
from vehicle_sim.scenario import build_scene

from paretolane.offline.closed_loop import closed_loop_run
from vehicle_sim import faults

REPLAN_INTERVAL = 0.5  # s: the default cadence


def fault_case(name: str, config: dict, drivers: dict, settings: dict):
    """(config with the fault, its scene, the RSU's planning state, the plan-once result, t_end, arm)."""
    config = {**config, "fault": {**config["fault"], "kind": name}}
    if name == "origin_leader_brakes":  # a moving leader in AV_LC's lane instead of the standing cars
        config["lane_change"] = {**config["lane_change"], "obstacle_count": 0}
    scene = build_scene(config, drivers)

    def arm(sim, t_start):
        faults.arm(sim, config["fault"], t_start)

    state = planning_state(scene, config, settings)
    return config, scene, state, plan(state, settings), state.t0 + state.steps * state.dt, arm


def plan_once_safety(name: str, config: dict, drivers: dict, settings: dict, mpc: dict, follow: bool = False):
    """run_safety of the plan-once RSU's selected plan on the fault, offline (None: no plan)."""
    config, scene, state, result, t_end, arm = fault_case(name, config, drivers, settings)
    if result.selected is None:
        return None
    log = closed_loop_run(scene, config, state, result.selected.decisions, mpc, t_end, arm, follow)
    return run_safety(log, drivers, state.t0)
