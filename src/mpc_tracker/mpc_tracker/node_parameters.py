"""The mpc_tracker node's own ROS parameters: schema (unit, meaning, range) for
`lc_ros.ros_shell.declare_parameters`; the defaults are in config/mpc_tracker_node.yaml. ROS-free, so
that tools can check an option against a node's range without importing the node."""

from __future__ import annotations

from lc_ros.config_io import Field
from lc_ros.signed_messages import auth_parameters
from lc_ros.v2x_auth import VEHICLE

# their values are in config/mpc_tracker_node.yaml
NODE_PARAMETERS = {
    "mpc_file": Field(str, "", "", "tracker parameters YAML ('' = the shipped mpc.yaml)"),
    "hold_after": Field(float, 120.0, "s", "lane-keeping reference kept after t_end", 0.0, 3600.0),
    "lane_width": Field(float, 3.5, "m", "lane width of the road: the onboard safety layer's lane bands", 2.0, 6.0),
    **auth_parameters(VEHICLE),
}
