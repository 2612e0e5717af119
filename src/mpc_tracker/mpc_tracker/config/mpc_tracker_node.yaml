# mpc_tracker node: its own ROS parameters (--ros-args -p name:=value overrides each).
# Ranges and meanings: NODE_PARAMETERS in mpc_tracker/node_parameters.py; the controller itself is
# configured in mpc_file (the shipped mpc.yaml) and `overrides`.
mpc_file: ""                # tracker parameters YAML ("" = the shipped mpc.yaml)
hold_after: 120.0           # lane-keeping reference kept after t_end (s), 0..3600
lane_width: 3.5             # lane width of the road: the onboard safety layer's lane bands (m), 2..6
keys_folder: ""             # V2X keys (`paretolane keys init`): a plan not signed by a certified signer is rejected ("" = nothing checked)
auth_window: 1.0            # a signed plan generated further than this from the node's clock is rejected (s), 0.01..3600
