# rsu_planner node: its own ROS parameters (--ros-args -p name:=value overrides each).
# Meanings: NODE_PARAMETERS in rsu_planner/node_parameters.py; the planner itself is configured in
# planner_file (the shipped planner.yaml) and `planner_overrides`.
planner_file: ""            # planner settings YAML ("" = the shipped planner.yaml)
selection_rule: ""          # the front point published: min_norm, leftmost or weighted_sum ("" = the file's)
evaluation_processes: 2     # processes sharing each population's evaluation (1-16; 1 = the node alone); same plan for any value
warm_up_plan: true          # plan once on the configured scenario at start, unpublished, so the first request is planned at full speed
intake_batch: 5000          # requests taken from the reader at once (1-10^6); all admitted (checked, queued) before any is planned, so a flood's refusals never hold a plan
refusal_backlog: 20000      # refusals (INVALID_INPUT, REJECTED, EXPIRED) waiting to be published (1-10^7); beyond, the oldest is dropped unsent and counted
refusals_per_turn: 100      # refusals published between two looks at the request reader (1-10^6): a plan waits for at most this many (~0.4 ms each)
keys_folder: ""             # V2X keys (`paretolane keys init`): signs plans and fronts; takes states and requests only from the simulator ("" = unsigned, nothing checked)
signer: rsu                 # this node's signer name: its key <keys_folder>/<signer>.key, its certificate <signer>.crt
auth_window: 1.0            # a signed message generated further than this from the node's clock is rejected (s), 0.01..3600
