"""Deterministic faults: the world departs from what the RSU predicts (scenario `fault:`).

- `leader_brakes`: the target-lane vehicle ahead of the gap (vehicle 10 in the paper's
  scenario) brakes at `brake_decel` for `brake_duration` from `brake_after` after the first
  plan's t_start, then holds its speed (`SceneSimulator.prescribe`);
- `aggressive_follower`: the first target-lane follower (vehicle 11) drives faster and
  closer than the class it belongs to: desired speed `follower_desired_speed`, maximum
  acceleration times `follower_accel_factor`, time headway (AV) or reaction time (HV) times
  `follower_headway_factor`;
- `upstream_joiner`: a vehicle the RSU's state at t0 does not hold (it is on an on-ramp beside
  the target lane, on no lane the RSU plans on) drives at `join_speed` and enters the target
  lane `join_after` after t0 right behind the first follower (vehicle 11), `join_gap` behind
  its rear had vehicle 11 kept its t0 speed; from then on it follows on its class model
  (`joiner_class`, nominal values, desired speed `join_speed`, no noise). The ramp is not
  modelled beyond that: the joiner holds its speed on it and nobody reacts to it there;
- `stopped_ahead`: a broken-down car appears, standing, in the target lane ahead of the gap,
  `stopped_after` after the first plan's t_start, with `stopped_gap` m of net gap ahead of
  AV_LC's front bumper then (between vehicle 10 and the gap, or farther ahead: then vehicle 10,
  too, meets it); it enters behind the nearest target-lane vehicle ahead of it, and the one
  that followed that vehicle follows it. It is a stopped vehicle (ROLE_OBSTACLE): the RSU does
  not plan with stopped vehicles in the target lane, so it is the vehicle's own safety layer
  that must see it. Before it appears it stands on the ramp;
- `origin_leader_brakes`: the origin lane has no standing cars (`lane_change.obstacle_count`
  0) but a vehicle ahead of AV_LC, `origin_gap` m of net gap ahead at t0 at AV_LC's speed,
  holding it (AV_LC follows it on IDM before t_start); it brakes as `leader_brakes`' vehicle
  does (`brake_decel`, `brake_duration` from `brake_after` after t_start) while AV_LC may still
  be in its lane.

The same code runs in the simulator node (the Lockstep) and in every offline run.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
from lc_ros.config_io import ConfigError, Field

from vehicle_sim.parameters import AV, EXTERNAL, HV, DriverParams, driver_params
from vehicle_sim.platoon import NO_LEADER, PlatoonState
from vehicle_sim.road import OBSTACLE_ID_BASE, RAMP_LANE, ROLE_AV, ROLE_HV, ROLE_OBSTACLE, first_obstacle_id

FAULT_KINDS = (
    "none",
    "leader_brakes",
    "aggressive_follower",
    "upstream_joiner",
    "stopped_ahead",
    "origin_leader_brakes",
)
JOINER_ID = 2 * OBSTACLE_ID_BASE  # the upstream joiner's id below 1000 target-lane vehicles (joiner_id)
FAULT_SCHEMA = {
    "kind": Field(str, "none", "", "which fault", choices=FAULT_KINDS),
    "brake_after": Field(
        float, 1.0, "s", "leader_brakes, origin_leader_brakes: from t_start of the first plan", 0.0, 60.0
    ),
    "brake_decel": Field(float, 6.0, "m/s^2", "leader_brakes, origin_leader_brakes: its deceleration", 0.1, 9.0),
    "brake_duration": Field(float, 2.0, "s", "leader_brakes, origin_leader_brakes: how long", 0.0, 60.0),
    "follower_desired_speed": Field(float, 35.0, "m/s", "aggressive_follower: desired speed", 1.0, 60.0),
    "follower_accel_factor": Field(float, 2.0, "", "aggressive_follower: times the maximum acceleration", 0.1, 10.0),
    "follower_headway_factor": Field(
        float, 0.5, "", "aggressive_follower: times the time headway (AV) or reaction time (HV)", 0.1, 10.0
    ),
    "join_after": Field(float, 1.0, "s", "upstream_joiner: from t0 to its entering the target lane", 0.0, 60.0),
    "join_speed": Field(float, 35.0, "m/s", "upstream_joiner: its speed (and desired speed)", 1.0, 60.0),
    "join_gap": Field(float, 30.0, "m", "upstream_joiner: its net gap behind vehicle 11 at the join", 0.0, 500.0),
    "joiner_class": Field(str, "AV", "", "upstream_joiner: its driver class", choices=("AV", "HV")),
    "stopped_after": Field(
        float, 1.0, "s", "stopped_ahead: from t_start of the first plan to its appearing", 0.0, 60.0
    ),
    "stopped_gap": Field(float, 80.0, "m", "stopped_ahead: its net gap ahead of AV_LC then", 0.0, 500.0),
    "origin_gap": Field(float, 30.0, "m", "origin_leader_brakes: its net gap ahead of AV_LC at t0", 2.0, 500.0),
}


def apply_to_scene(scene, fault: dict, drivers: dict):
    """The scene with the fault's drivers or vehicles (a copy; the same scene without either)."""
    if fault["kind"] == "upstream_joiner":
        return with_upstream_joiner(scene, fault, drivers)
    if fault["kind"] == "stopped_ahead":
        return with_standing_car(scene, drivers)
    if fault["kind"] == "origin_leader_brakes":
        return with_origin_leader(scene, fault, drivers)
    if fault["kind"] != "aggressive_follower":
        return scene
    params = DriverParams(**{f.name: getattr(scene.params, f.name).copy() for f in fields(DriverParams)})
    j = scene.follower
    params.desired_speed[j] = fault["follower_desired_speed"]
    params.max_accel[j] *= fault["follower_accel_factor"]
    if params.model[j] == HV:
        params.reaction_time[j] *= fault["follower_headway_factor"]
    else:
        params.time_headway[j] *= fault["follower_headway_factor"]
    return replace(scene, params=params)


def with_upstream_joiner(scene, fault: dict, drivers: dict):
    """The scene with the joiner appended, on the ramp, placed to reach its join point at its
    join time (where vehicle 11 would be `join_gap` ahead of it at its t0 speed)."""
    model = AV if fault["joiner_class"] == "AV" else HV
    own = outside_driver(model, drivers)  # holds its speed on the ramp
    own.desired_speed[:] = fault["join_speed"]
    s, f, after, speed = scene.state, scene.follower, fault["join_after"], fault["join_speed"]
    x_join = s.x[f] + s.v[f] * after - scene.params.length[f] - fault["join_gap"]
    role = ROLE_AV if model == AV else ROLE_HV
    return with_vehicle(scene, own, x_join - speed * after, speed, joiner_id(len(scene.target_lane)), role, RAMP_LANE)


def with_standing_car(scene, drivers: dict):
    """The scene with the broken-down car of `stopped_ahead` appended, standing on the ramp at
    AV_LC's position until it appears (`arm` places it)."""
    own = outside_driver(AV, drivers)  # it stands: no acceleration
    x = scene.state.x[scene.av_lc]
    return with_vehicle(scene, own, x, 0.0, standing_car_id(len(scene.target_lane)), ROLE_OBSTACLE, RAMP_LANE)


def with_origin_leader(scene, fault: dict, drivers: dict):
    """The scene with `origin_leader_brakes`' vehicle appended in AV_LC's lane, `origin_gap` ahead of
    it at its speed (a nominal AV holding that speed until it brakes), and AV_LC following it."""
    if scene.obstacles.size:
        raise ConfigError(
            f"fault.kind: 'origin_leader_brakes' needs lane_change.obstacle_count 0; the scene has "
            f"{scene.obstacles.size}"
        )
    own = outside_driver(AV, drivers)
    s, i = scene.state, scene.av_lc
    x = s.x[i] + fault["origin_gap"] + own.length[0]
    lane = scene.lanes[i]
    scene = with_vehicle(scene, own, x, s.v[i], origin_leader_id(len(scene.target_lane)), ROLE_AV, lane)
    scene.leader[i] = scene.leader.size - 1  # AV_LC follows it before its lane change
    return scene


def outside_driver(model: int, drivers: dict):
    """A fault vehicle's driver: its class's nominal values, no noise, driven from outside
    (EXTERNAL: it holds its speed until an event or a join gives it a model)."""
    own = driver_params([model], drivers)
    own.noise_sigma[:] = 0.0
    own.model = np.array([EXTERNAL], dtype=own.model.dtype)
    return own


def with_vehicle(scene, params, x: float, v: float, vehicle_id: int, role: int, lane: int):
    """The scene with one vehicle appended (front bumper x, speed v, no acceleration), leading nobody."""
    s = scene.state
    state = PlatoonState(s.t, np.append(s.x, x), np.append(s.v, v), np.append(s.a, 0.0), np.append(s.jerk, 0.0))
    return replace(
        scene,
        state=state,
        params=scene.params.appended(params),
        ids=np.append(scene.ids, vehicle_id),
        roles=np.append(scene.roles, role),
        lanes=np.append(scene.lanes, lane),
        leader=np.append(scene.leader, NO_LEADER),
    )


def origin_leader_id(vehicles: int) -> int:
    """`origin_leader_brakes`' vehicle's id beside `vehicles` target-lane vehicles: the joiner's + 2."""
    return joiner_id(vehicles) + 2


def standing_car_id(vehicles: int) -> int:
    """The broken-down car's id beside `vehicles` target-lane vehicles: the joiner's + 1."""
    return joiner_id(vehicles) + 1


def joiner_id(vehicles: int) -> int:
    """The upstream joiner's id beside `vehicles` target-lane vehicles: twice the stopped vehicles' first."""
    return 2 * first_obstacle_id(vehicles)


def arm(sim, fault: dict, t_start: float) -> None:
    """Set up the fault's events once the first plan's execution point is known."""
    if fault["kind"] == "upstream_joiner":
        joiner = int(np.flatnonzero(sim.scene.ids == joiner_id(len(sim.scene.target_lane)))[0])
        model = AV if fault["joiner_class"] == "AV" else HV
        sim.schedule_join(joiner, sim.t0 + fault["join_after"], sim.scene.follower, model)
        return
    if fault["kind"] == "stopped_ahead":
        car = int(np.flatnonzero(sim.scene.ids == standing_car_id(len(sim.scene.target_lane)))[0])
        length = sim.scene.params.length[car]
        sim.schedule_join(car, t_start + fault["stopped_after"], None, EXTERNAL,
                          lambda state: state.x[sim.scene.av_lc] + fault["stopped_gap"] + length)  # fmt: skip
        return
    if fault["kind"] not in ("leader_brakes", "origin_leader_brakes"):
        return
    begin, end, decel = (
        t_start + fault["brake_after"],
        t_start + fault["brake_after"] + fault["brake_duration"],
        fault["brake_decel"],
    )
    if fault["kind"] == "leader_brakes":
        braking = sim.scene.leader[sim.scene.follower]  # the vehicle ahead of the gap
    else:
        braking = int(np.flatnonzero(sim.scene.ids == origin_leader_id(len(sim.scene.target_lane)))[0])
    sim.prescribe(braking, lambda t: -decel if t < end - 1e-9 else 0.0, begin)
