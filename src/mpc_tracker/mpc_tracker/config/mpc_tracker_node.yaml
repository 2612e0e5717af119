# mpc_tracker node: its own ROS parameters (--ros-args -p name:=value overrides each).
# Ranges and meanings: NODE_PARAMETERS in mpc_tracker/node_parameters.py; the controller itself is
# configured in mpc_file (the shipped mpc.yaml) and `overrides`.
mpc_file: ""                # tracker parameters YAML ("" = the shipped mpc.yaml)
hold_after: 120.0           # lane-keeping reference kept after t_end (s), 0..3600
lane_width: 3.5             # lane width of the road: the onboard safety layer's lane bands (m), 2..6
keys_folder: ""             # V2X keys (`paretolane keys init`): signs its commands as AV_LC; takes plans only from the RSU, states and requests only from the simulator ("" = unsigned, nothing checked)
signer: vehicle-0           # this node's signer name: its key <keys_folder>/<signer>.key, its certificate <signer>.crt
auth_window: 1.0            # a signed message generated further than this from the node's clock is rejected (s), 0.01..3600
