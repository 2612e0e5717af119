"""Deterministic faults: the world departs from what the RSU predicts (scenario `fault:`).

- `leader_brakes`: the target-lane vehicle ahead of the gap (vehicle 10 in the paper's
  scenario) brakes at `brake_decel` for `brake_duration` from `brake_after` after the first
  plan's t_start, then holds its speed (`SceneSimulator.prescribe`);
- `aggressive_follower`: the first target-lane follower (vehicle 11) drives faster and
  closer than the class it belongs to: desired speed `follower_desired_speed`, maximum
  acceleration times `follower_accel_factor`, time headway (AV) or reaction time (HV) times
  `follower_headway_factor`.

The same code runs in the simulator node (the Lockstep) and in every offline run.
"""

from __future__ import annotations

from dataclasses import fields, replace

from lc_ros.config_io import Field

from vehicle_sim.parameters import HV, DriverParams

FAULT_KINDS = ("none", "leader_brakes", "aggressive_follower")
FAULT_SCHEMA = {
    "kind": Field(str, "none", "", "which fault", choices=FAULT_KINDS),
    "brake_after": Field(float, 1.0, "s", "leader_brakes: from t_start of the first plan", 0.0, 60.0),
    "brake_decel": Field(float, 6.0, "m/s^2", "leader_brakes: its deceleration", 0.1, 9.0),
    "brake_duration": Field(float, 2.0, "s", "leader_brakes: how long", 0.0, 60.0),
    "follower_desired_speed": Field(float, 35.0, "m/s", "aggressive_follower: desired speed", 1.0, 60.0),
    "follower_accel_factor": Field(float, 2.0, "", "aggressive_follower: times the maximum acceleration", 0.1, 10.0),
    "follower_headway_factor": Field(
        float, 0.5, "", "aggressive_follower: times the time headway (AV) or reaction time (HV)", 0.1, 10.0
    ),
}


def apply_to_scene(scene, fault: dict):
    """The scene with the fault's drivers (a copy; the same scene without a driver fault)."""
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


def arm(sim, fault: dict, t_start: float) -> None:
    """Set up the fault's events once the first plan's execution point is known."""
    if fault["kind"] != "leader_brakes":
        return
    begin, end, decel = (
        t_start + fault["brake_after"],
        t_start + fault["brake_after"] + fault["brake_duration"],
        fault["brake_decel"],
    )
    sim.prescribe(sim.scene.follower - 1, lambda t: -decel if t < end - 1e-9 else 0.0, begin)
