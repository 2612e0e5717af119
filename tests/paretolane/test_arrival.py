"""A lane change ends where the car is: the simulator gives a tracked lane changer back to its
car-following model only once it has reached the lane (vehicle_sim.road.settled_in_lane), in
the offline closed loop and in the lockstep alike. A tracker that lags (its steering rate held
low, swept) used to leave the car up to 0.3 m (1.2 m in a receding run) off the centre at t_end,
from where it jumped onto the centre in one step with its heading set straight."""

from __future__ import annotations

import numpy as np
import pytest
from mpc_tracker.settings import load_mpc_settings
from paretolane.offline.closed_loop import closed_loop_run
from rsu_planner.settings import load_planner_settings
from rsu_planner.state import planning_state
from vehicle_sim.parameters import load_drivers
from vehicle_sim.road import settled_in_lane
from vehicle_sim.scenario import build_scene, load_scenario

from lc_ros import messages

CONFIG, DRIVERS = load_scenario(), load_drivers()
LANE = CONFIG["lane_change"]


def lateral_jumps(y: np.ndarray, heading: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
    """How far each step's lateral move of a centre exceeds what its speed and the largest
    heading of the run allow (> 0: it moved sideways faster than it can drive)."""
    reach = dt * np.max(v) * np.sin(np.max(np.abs(heading))) * 1.05
    return np.abs(np.diff(y)) - reach


@pytest.mark.parametrize("steer_rate", [0.01, 0.02, 0.03, 0.5])
def test_the_offline_loop_hands_the_car_back_only_once_it_is_in_the_lane(steer_rate):
    scene = build_scene(CONFIG, DRIVERS)
    state = planning_state(scene, CONFIG, load_planner_settings())
    mpc = load_mpc_settings(overrides=[f"bounds.steer_rate_max={steer_rate}"])
    log = closed_loop_run(scene, CONFIG, state, [0.0, 3.0, 22.0, 0.0], mpc, state.t0 + 20.0, follow_after=True)
    j = log.column(0)
    heading = log.heading[:, j]
    y = log.y_front[:, j] - 0.5 * log.length[j] * np.sin(heading)
    assert np.all(lateral_jumps(y, heading, log.v[:, j], CONFIG["dt"]) <= 1e-9)
    assert settled_in_lane(y[-1], heading[-1], LANE["lane_width"], LANE)  # it did arrive, later


@pytest.mark.parametrize("steer_rate", [0.005, 0.02, 0.5])
def test_the_lockstep_hands_the_car_back_only_once_it_is_in_the_lane(steer_rate):
    """The receding lockstep (the node graph's, in one process): the same rule, in every state it
    publishes. At 0.005 rad/s the car cannot steer back and never settles (it drifts on, as such
    a car would): it is tracked to the run's end, never put on the centre (it was, 1.1 m at once)."""
    from paretolane.offline.services_loop import services_run

    settings = load_planner_settings(overrides=["replan.interval=0.5", "solver.population=20", "solver.generations=3"])
    mpc = load_mpc_settings(overrides=[f"bounds.steer_rate_max={steer_rate}"])
    run = services_run(CONFIG, DRIVERS, settings, mpc, {"receding_interval": 0.5})
    decoded = [messages.vehicles_from_cdr(run.states[t]) for t in sorted(run.states)]
    rows = [(v.y[k], v.heading[k], v.v[k]) for v in decoded for k in np.flatnonzero(v.ids == 0)]
    y, heading, speed = (np.array(column) for column in zip(*rows, strict=True))
    assert np.all(lateral_jumps(y, heading, speed, CONFIG["dt"]) <= 1e-9)
