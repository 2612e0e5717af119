"""The rsu_planner node's own ROS parameters: schema (unit, meaning, range) for
`lc_ros.ros_shell.declare_parameters`; the defaults are in config/rsu_planner_node.yaml. ROS-free, so
that tools can check an option against a node's range without importing the node."""

from __future__ import annotations

from lc_ros.config_io import Field
from lc_ros.signed_messages import auth_parameters
from lc_ros.v2x_auth import RSU

from rsu_planner.parallel import MAX_PROCESSES
from rsu_planner.plan_message import SELECTIONS

# their values are in config/rsu_planner_node.yaml
NODE_PARAMETERS = {
    "planner_file": Field(str, "", "", "planner settings YAML ('' = the shipped planner.yaml)"),
    "selection_rule": Field(
        str,
        "",
        "",
        "the front point published: min_norm, leftmost or weighted_sum ('' = the file's)",
        choices=("", *SELECTIONS),
    ),
    "evaluation_processes": Field(
        int, 2, "", "processes that share each population's evaluation (1 = this one only)", 1, MAX_PROCESSES
    ),
    "warm_up_plan": Field(bool, True, "", "plan once on the configured scenario at start, unpublished"),
    "intake_batch": Field(int, 5000, "", "requests taken at once, all admitted before any is planned", 1, 10**6),
    "refusal_backlog": Field(int, 20000, "", "refusals waiting to be published; beyond, the oldest dropped", 1, 10**7),
    "refusals_per_turn": Field(int, 100, "", "refusals published between two looks at the request reader", 1, 10**6),
    **auth_parameters(RSU),
}
