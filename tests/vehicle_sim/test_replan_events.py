"""The one order of a tracked lane change's events under the receding RSU (vehicle_sim.replan_events),
on the real simulator: each gate at and beside its condition, and both loops using it."""

from __future__ import annotations

import ast

import pytest
from conftest import REPO_ROOT
from vehicle_sim.parameters import load_drivers
from vehicle_sim.replan_events import ARRIVED, RETURNED, apply_decision, settle_lane_change
from vehicle_sim.run import SceneSimulator
from vehicle_sim.scenario import build_scene, load_scenario

CONFIG = load_scenario()
WIDTH = CONFIG["lane_change"]["lane_width"]


@pytest.fixture(scope="module")
def scene():
    return build_scene(CONFIG, load_drivers())


def simulator(scene, start_in: float) -> tuple[SceneSimulator, float]:
    """A simulator at its first step (time t0) with the lane change scheduled `start_in` s later."""
    sim = SceneSimulator(scene, CONFIG)
    sim.schedule_lane_change(sim.t + start_in)
    return sim, sim.t


def test_a_decision_moves_or_drops_the_schedule_only_before_the_execution_point(scene):
    sim, t0 = simulator(scene, 2.0)
    assert apply_decision(sim, t0 + 1.0, t0 + 3.0) and sim.t_start == t0 + 3.0
    assert apply_decision(sim, t0 + 1.0, None) and sim.t_start is None  # cancelled
    sim, t0 = simulator(scene, 0.0)  # in stage 2 from t0: the lane change is driven on
    assert not apply_decision(sim, t0, t0 + 3.0) and sim.t_start == t0
    assert not apply_decision(sim, t0, None) and sim.t_start == t0
    just_before, t0 = simulator(scene, 0.1)
    assert apply_decision(just_before, t0, None) and just_before.t_start is None


@pytest.mark.parametrize("aborting", [False, True])
def test_the_lane_change_ends_only_at_t_end_and_settled_in_the_lane_it_aims_at(scene, aborting):
    centres = []

    def settled_at(centre):
        return lambda asked: centres.append(asked) or asked == centre

    sim, t = simulator(scene, 0.0)
    assert settle_lane_change(sim, t, False, aborting, settled_at(0.0 if aborting else WIDTH), WIDTH) is None
    assert centres == [] and sim.in_stage2(t)  # before t_end nothing is asked
    wrong = WIDTH if aborting else 0.0
    assert settle_lane_change(sim, t, True, aborting, settled_at(wrong), WIDTH) is None  # not there yet
    assert sim.in_stage2(t) and not sim.finished
    right = 0.0 if aborting else WIDTH
    assert settle_lane_change(sim, t, True, aborting, settled_at(right), WIDTH) == (RETURNED if aborting else ARRIVED)
    assert centres[-1] == right and not sim.in_stage2(t)


def test_both_receding_loops_take_their_events_from_the_one_rule():
    """The offline loop and the lockstep: neither changes the schedule of a receding lane change
    itself (a copy of the rule would drift); each calls both functions."""
    callers = {
        "src/paretolane/paretolane/offline/closed_loop.py": "receding_run",
        "src/vehicle_sim/vehicle_sim/lockstep.py": "_receding_events",
    }
    for path, function in callers.items():
        tree = ast.parse((REPO_ROOT / path).read_text())
        body = next(n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name == function)
        called = {n.func.attr if isinstance(n.func, ast.Attribute) else getattr(n.func, "id", "")
                  for n in ast.walk(body) if isinstance(n, ast.Call)}  # fmt: skip
        assert {"apply_decision", "settle_lane_change"} <= called, path
        assert not called & {"cancel_lane_change", "schedule_lane_change", "finish_lane_change", "end_lane_change"}, (
            path
        )
