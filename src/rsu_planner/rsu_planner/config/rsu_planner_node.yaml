# rsu_planner node: its own ROS parameters (--ros-args -p name:=value overrides each).
# Meanings: NODE_PARAMETERS in rsu_planner/node_parameters.py; the planner itself is configured in
# planner_file (the shipped planner.yaml) and `planner_overrides`.
planner_file: ""            # planner settings YAML ("" = the shipped planner.yaml)
selection_rule: ""          # the front point published: min_norm, leftmost or weighted_sum ("" = the file's)
evaluation_processes: 2     # processes sharing each population's evaluation (1-16; 1 = the node alone); same plan for any value
warm_up_plan: true          # plan once on the configured scenario at start, unpublished, so the first request is planned at full speed
