"""The vehicle_sim node's own ROS parameters: schema (unit, meaning, range) for
`lc_ros.ros_shell.declare_parameters`; the defaults are in config/vehicle_sim_node.yaml. ROS-free, so
that tools can check an option against a node's range without importing the node."""

from __future__ import annotations

from lc_ros.config_io import Field
from lc_ros.signed_messages import auth_parameters
from lc_ros.v2x_auth import SIMULATOR

# their values are in config/vehicle_sim_node.yaml
NODE_PARAMETERS = {
    "expected_subscribers": Field(
        int, 0, "", "wait for this many /traffic/state subscribers before publishing", 0, 100
    ),
    "expected_readers": Field(
        str, "", "", "nodes that must read /traffic/state before publishing, comma-separated ('' = any)"
    ),
    "startup_timeout": Field(float, 30.0, "s", "time to wait for those subscribers", 0.0, 600.0),
    "step_timeout": Field(float, 20.0, "s", "time to wait for a step's input (plan, command)", 0.1, 600.0),
    "watchdog": Field(
        float, 10.0, "s", "wall time an input is waited for before the vehicle goes on without it (0: off)", 0.0, 600.0
    ),
    "fallback_lateral_time": Field(
        float, 2.0, "s", "the car's own lateral law: time to close its offset to the lane centre", 0.1, 60.0
    ),
    "fallback_max_lateral_speed": Field(float, 1.0, "m/s", "the car's own lateral law: fastest sideways", 0.1, 5.0),
    "fallback_heading_time": Field(
        float, 0.5, "s", "the car's own lateral law: time to reach the heading it needs", 0.05, 10.0
    ),
    "fallback_max_steer": Field(float, 0.1, "rad", "the car's own lateral law: steering bound", 0.01, 0.6),
    "fallback_decel": Field(float, 6.0, "m/s^2", "its safety layer: braking the safe speed leaves room for", 1.0, 9.0),
    "fallback_leader_decel": Field(
        float, 6.0, "m/s^2", "its safety layer: least braking assumed of a vehicle ahead", 1.0, 12.0
    ),
    "fallback_standstill_gap": Field(
        float, 2.0, "m", "its safety layer: net gap kept to a standing vehicle ahead", 0.0, 20.0
    ),
    "fallback_emergency_decel": Field(float, 9.0, "m/s^2", "its safety layer: the hardest it brakes", 1.0, 12.0),
    "tail": Field(float, 10.0, "s", "time simulated after t_end", 0.0, 600.0),
    "infeasible_hold": Field(float, 30.0, "s", "time simulated after t0 while no plan is feasible", 0.0, 600.0),
    "replan_interval": Field(float, 1.0, "s", "time between requests while no plan is feasible", 0.1, 60.0),
    "wheelbase": Field(float, 2.8, "m", "AV_LC's wheelbase in the bicycle model (the plant)", 0.5, 10.0),
    "receding_interval": Field(
        float, 0.0, "s", "time between replan requests while a lane change is active (0: plan once)", 0.0, 60.0
    ),
    "receding_latency": Field(
        float, 0.1, "s", "time from a replan's state to the step its answer applies at", 0.0, 5.0
    ),
    "publish_lead": Field(
        float, 0.0, "s", "time before t0 from which the warming-up target lane is published", 0.0, 3600.0
    ),
    "backend": Field(
        str,
        "",
        "",
        "traffic engine from t0: builtin or sumo ('' = the scenario's `backend`)",
        choices=("", "builtin", "sumo"),
    ),
    "sumo_folder": Field(str, "", "", "write the SUMO backend's network and routes here ('' = a temporary folder)"),
    "timing_file": Field(str, "", "", "write the real-time factor and wall time per phase here as JSON ('' = none)"),
    **auth_parameters(SIMULATOR),
}
