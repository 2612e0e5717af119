# workzone_sim node (paretolane/graph/workzone_node.py): its own ROS parameters (--ros-args -p name:=value
# overrides each). Meanings: NODE_PARAMETERS there; the work zone itself is configured by workzone_file
# (the shipped workzone.yaml) and `overrides`, the drivers by `driver_overrides`.
workzone_file: ""           # work-zone YAML ("" = the shipped vehicle_sim/config/workzone.yaml)
arm: cooperative            # the RSU arm: leftmost, pareto, cooperative (zipper merge order) or cooperative-fifo
seed: 1                     # SUMO's seed: the arrivals and the drivers' imperfection (0-2^31-1)
figures_file: ""            # where the run's figures go at its end (JSON; "" = nowhere)
sumo_folder: ""             # SUMO's network and route files ("" = a temporary folder, removed)
answer_timeout: 120.0       # longest wait for an answer, an advice or the readers' acknowledgement (s), 0.1..3600; beyond: exit 1 naming it
expected_subscribers: 2     # readers of the state and the requests to wait for before the run (the RSU and the recorder), 1..100
expected_readers: ""        # nodes among them that must read both, comma-separated ("" = any); each seen, every reader matched
keys_folder: ""             # V2X keys (`paretolane keys init`): signs states and requests; takes plans and advice only from the RSU ("" = unsigned)
signer: simulator           # this node's signer name: its key <keys_folder>/<signer>.key, its certificate <signer>.crt
auth_window: 1.0            # a signed message generated further than this from the simulation's time is rejected (s), 0.01..3600
