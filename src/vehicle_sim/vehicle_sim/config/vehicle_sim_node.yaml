# vehicle_sim node: its own ROS parameters (--ros-args -p name:=value overrides each).
# Ranges and meanings: NODE_PARAMETERS in vehicle_sim/node_parameters.py. The scenario and driver
# parameters come from scenario_file / drivers_file (scenario_default.yaml, drivers.yaml).
expected_subscribers: 0     # wait for this many /traffic/state subscribers before publishing (-), 0..100
expected_readers: ""        # nodes among them that must read /traffic/state, comma-separated ("" = any); each seen, every reader matched
startup_timeout: 30.0       # time to wait for those subscribers (s), 0..600
step_timeout: 20.0          # time to wait for a step's input, the plan or a command, before exit status 3 (s), 0.1..600
watchdog: 10.0              # wall time an input is waited for before the vehicle goes on without it: a silent RSU leaves AV_LC in its lane, a silent tracker hands it to its own fallback (s), 0 = off; at or above step_timeout it never acts
fallback_lateral_time: 2.0  # the car's own fallback: time to close its lateral offset to the lane centre (s), 0.1..60
fallback_max_lateral_speed: 1.0  # the fallback's fastest sideways motion (m/s), 0.1..5
fallback_heading_time: 0.5  # the fallback: time to reach the heading that lateral speed needs (s), 0.05..10
fallback_max_steer: 0.1     # the fallback's steering bound (rad), 0.01..0.6
fallback_decel: 6.0         # its safety layer (vehicle_sim.onboard_guard): braking the safe speed leaves room for (m/s^2), 1..9
fallback_leader_decel: 6.0  # its safety layer: least braking assumed of a vehicle ahead (m/s^2), 1..12
fallback_standstill_gap: 2.0  # its safety layer: net gap kept to a standing vehicle ahead (m), 0..20
fallback_emergency_decel: 9.0  # its safety layer: the hardest it brakes, a car's emergency deceleration (m/s^2), 1..12
tail: 10.0                  # time simulated after t_end (s), 0..600
infeasible_hold: 30.0       # time simulated after t0 while no plan is feasible (s), 0..600
replan_interval: 1.0        # time between lane-change requests while no plan is feasible (s), 0.1..60
wheelbase: 2.8              # AV_LC's wheelbase in the bicycle model, the plant (m), 0.5..10
receding_interval: 0.0      # time between replan requests while a lane change is active (s), 0..60; 0 = plan once;
                            # the planner's replan.interval must be the same (launchers set both)
receding_latency: 0.1       # time from a replan's state to the step its answer applies at (s), 0..5; = replan.latency
publish_lead: 0.0           # time before t0 from which the warming-up target lane is published (s), 0..3600
backend: ""                 # traffic engine from t0: builtin | sumo ("" = the scenario's backend key)
sumo_folder: ""             # write the SUMO backend's network and routes here ("" = a temporary folder, removed)
timing_file: ""             # write the real-time factor and wall time per phase here as JSON ("" = none)
keys_folder: ""             # V2X keys (`paretolane keys init`): signs states and requests; takes plans only from the RSU, commands only from AV_LC's own key ("" = unsigned, nothing checked)
signer: simulator           # this node's signer name: its key <keys_folder>/<signer>.key, its certificate <signer>.crt
auth_window: 1.0            # a signed message generated further than this from the node's clock is rejected (s), 0.01..3600
