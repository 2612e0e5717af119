"""CommonRoad's reactive planner (commonroad-reactive-planner 2025.1: the sampling-based Frenet
planner of Werling et al. 2010, the CommonRoad benchmark's reference planner) planning AV_LC's
lane change on its own, as its users run it.

Its own cost function, sampling and kinematic checks at their defaults
(`ReactivePlannerConfiguration()`); its reference path the target lane's centre line; its
desired speed AV_LC's own (the AV class's v0), its velocity samples about the current speed
(as its example `run_planner.py` sets them); every other vehicle an obstacle predicted at
constant velocity (`peers.commonroad_scene`). The vehicle's size and wheelbase are the
project's (its steering angles then match the tracker's bicycle), its acceleration bound the
tracker's. A plan is a time-sampled reference for the project's tracker: positions shifted
from the planner's rear axle to the front bumper, the project's point.
"""

from __future__ import annotations

import copy
import logging
import time
from dataclasses import dataclass

import numpy as np
from mpc_tracker.reference import Reference

from paretolane.peers import require_python_protobuf
from paretolane.peers.commonroad_scene import Snapshot, commonroad_scene

LOGGER_NAME = "RP_LOGGER"  # the reactive planner's logger


@dataclass
class FrenetPlan:
    reference: Reference | None  # None: the planner found no trajectory
    wall_time: float  # s
    reason: str  # "" or why there is no trajectory


class FrenetPlanner:
    """One vehicle's reactive planner; `plan` from a snapshot of every vehicle."""

    def __init__(self, lane_width: float, length: float, width: float, wheelbase: float, accel_max: float,
                 horizon_steps: int, dt: float, road_behind: float, road_ahead: float,
                 deviation: tuple[float, float] = (np.inf, np.inf)):  # fmt: skip
        require_python_protobuf()
        from commonroad_rp.utility.config import ReactivePlannerConfiguration

        self.lane_width, self.dt, self.steps = lane_width, dt, horizon_steps
        self.road_behind, self.road_ahead = road_behind, road_ahead
        self.deviation = deviation  # (longitudinal, lateral) m: farther from the last plan, plan from the car
        config = ReactivePlannerConfiguration()
        config.planning.dt, config.planning.time_steps_computation = dt, horizon_steps
        config.planning.planning_horizon = dt * horizon_steps
        vehicle = config.vehicle
        vehicle.length, vehicle.width, vehicle.a_max = length, width, accel_max
        # the wheelbase split as in the planner's default car, scaled to the project's wheelbase
        share = vehicle.wb_rear_axle / (vehicle.wb_front_axle + vehicle.wb_rear_axle)
        vehicle.wb_rear_axle, vehicle.wb_front_axle = share * wheelbase, (1 - share) * wheelbase
        vehicle._update_computed_params()
        config.debug.multiproc, config.debug.show_plots, config.debug.save_plots = False, False, False
        config.debug.logging_level = "ERROR"
        self.config = config
        self.road = self.frame = None  # (x_from, x_to) and the curvilinear frame, from the first plan
        self.previous = None  # (t, states, longitudinal, lateral) of the last plan
        logging.getLogger(LOGGER_NAME).setLevel(logging.ERROR)

    def plan(self, snapshot: Snapshot, ego: int, t_now: float, desired_speed: float) -> FrenetPlan:
        """A trajectory for `ego` over the horizon from t_now: from its own last plan's state at
        t_now while that plan lasts and the car is within `deviation` of it (Werling et al.'s
        temporal consistency, as the planner's example replans; Apollo's replanning rule), else
        from `ego`'s state in `snapshot`; the others from `snapshot`."""
        from commonroad_clcs.config import CLCSParams
        from commonroad_rp.reactive_planner import ReactivePlanner
        from commonroad_rp.utility.utils_coordinate_system import CoordinateSystem

        started = time.perf_counter()
        if self.road is None:  # one road and reference path for the whole run
            self.road = (float(np.min(snapshot.x_front)) - self.road_behind,
                         float(np.max(snapshot.x_front)) + self.road_ahead)  # fmt: skip
            line = np.linspace(*self.road, 2 + int((self.road[1] - self.road[0]) // 10.0))
            # CLCSParams() given: the planner's own default (None) fails in commonroad-clcs 2025.2
            self.frame = CoordinateSystem(np.c_[line, np.full_like(line, self.lane_width)], clcs_params=CLCSParams())
        scenario, problem = commonroad_scene(snapshot, ego, self.lane_width, self.dt, self.steps, *self.road)
        self.config.update(scenario=scenario, planning_problem=problem)
        initial = self._continued(t_now, snapshot, ego)
        planner = ReactivePlanner(self.config)
        planner.set_reference_path(coordinate_system=self.frame)
        if initial is not None:
            planner.reset(initial_state_cart=initial[0], initial_state_curv=initial[1], coordinate_system=self.frame)
        planner.set_desired_velocity(desired_velocity=desired_speed, current_speed=float(planner.x_0.velocity))
        try:
            optimal = planner.plan()
        except (AssertionError, ValueError, RuntimeError) as error:  # outside its curvilinear frame, say
            return FrenetPlan(None, time.perf_counter() - started, f"planner error: {error}")
        except TypeError as error:  # 2025.1's standstill branch formats a None cost when nothing was sampled
            return FrenetPlan(None, time.perf_counter() - started, f"planner error at a standstill: {error}")
        wall = time.perf_counter() - started
        if optimal is None:
            reasons = {k: v for k, v in planner.infeasible_reason_dict.items() if v}
            collided = planner.infeasible_count_collision
            return FrenetPlan(None, wall, f"no feasible trajectory (collision {collided}, kinematics {reasons})")
        states = optimal[0].state_list
        self.previous = (t_now, states, optimal[1], optimal[2])
        to_front = self.config.vehicle.wb_rear_axle + snapshot.length[ego] / 2
        heading = np.array([s.orientation for s in states])
        reference = Reference(
            t=t_now + self.dt * np.arange(len(states), dtype=float),
            x=np.array([s.position[0] for s in states]) + to_front * np.cos(heading),
            y=np.array([s.position[1] for s in states]) + to_front * np.sin(heading),
            heading=heading,
            v=np.array([s.velocity for s in states]),
            a=np.array([s.acceleration for s in states]),
            steer=np.array([s.steering_angle for s in states]),
        )
        return FrenetPlan(reference, wall, "")

    def _continued(self, t_now: float, snapshot: Snapshot, ego: int):
        """(Cartesian state, (longitudinal, lateral) curvilinear state) of the last plan at t_now,
        renumbered to time step 0 (the scenario's now); None past its end or where the car is
        farther from it than `deviation` (its rear axle against the plan's)."""
        if self.previous is None:
            return None
        t_plan, states, lon, lat = self.previous
        k = round((t_now - t_plan) / self.dt)
        if not 0 <= k < len(states):
            return None
        h = snapshot.heading[ego]
        back = self.config.vehicle.wb_rear_axle + snapshot.length[ego] / 2
        rear = (snapshot.x_front[ego] - back * np.cos(h), snapshot.y[ego] - back * np.sin(h))
        planned = states[k].position
        if abs(rear[0] - planned[0]) > self.deviation[0] or abs(rear[1] - planned[1]) > self.deviation[1]:
            return None
        state = copy.deepcopy(states[k])
        state.time_step = 0
        return state, (lon[k], lat[k])
