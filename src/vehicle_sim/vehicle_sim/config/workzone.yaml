# The work-zone bottleneck on SUMO (`paretolane experiment workzone`, docs/WORKZONE.md).
# Every key with its default, unit and range: vehicle_sim/workzone_scenario.py (WORKZONE_SCHEMA).
road:
  length: 3500.0           # entry to exit (m)
  lanes: 2                 # lanes; 3 = the three-lane variant; SUMO lane 0 (the rightmost) closes (-)
  lane_width: 3.5          # (m); the planner's D0
  speed_limit: 30.0        # on every lane (m/s)
  segment_length: 500.0    # SUMO edge length (m): SUMO's sublane model slows with the vehicles per edge
closure:
  start: 2500.0            # where lane 0 ends (m)
  length: 500.0            # closed length (m); lane 0 opens again after it
detector_offset: 100.0     # discharge detector, downstream of the closure's end (m)
demand:
  flow: 1800.0             # entering vehicles over all lanes, Poisson arrivals drawn from the seed (veh/h)
  av_share: 0.5            # share of AVs (-)
capacity:
  demand: 3600.0           # the capacity run (C1): demand on the zone's open lanes alone, above what they carry (veh/h)
simulation:
  duration: 1200.0         # simulated time (s)
  warmup: 300.0            # before the measurement window of discharge and travel times (s)
  dt: 0.1                  # SUMO step (s)
  lateral_resolution: 0.0  # SUMO sublane width (m); 0: no sublanes, SUMO LC2013 (with 0.5 m, SL2015, vehicles stuck at the
                           # lane end half in the open lane collapse its discharge to ~270 veh/h: docs/WORKZONE.md)
  sample_interval: 1.0     # time between the heatmap's samples (s)
coordination:
  distance: 400.0          # an AV on lane 0 asks the RSU from this far before the closure (m)
  retry_interval: 2.0      # between the requests of an AV without a plan (s)
  fallback_distance: 40.0  # an AV still without a plan this close to the closure merges by SUMO's model (m)
  selection_radius: 300.0  # the planner plans from the vehicles within this of the AV (m)
  obstacle_length: 5.0     # the closure, as the planner sees it: a stopped vehicle this long at its start (m)
  planner_overrides:       # planner.yaml keys for the bottleneck (key=value)
    - decisions.v_end=[5.0, 30.0]   # a congested open lane moves slower than the paper's 15 m/s floor (m/s)
    - constraints.v_min=0.0         # a queued AV may start its lane change slowly (m/s)
cooperative:               # the `cooperative` arm (docs/WORKZONE.md)
  distance: 1000.0         # an AV on lane 0 asks the RSU from this far before the closure, upstream of the queue (m)
  space_headway: 2.0       # gap advice: standstill gap the invited AV keeps to the changer (m)
  change_rate: 1.0         # gap advice: SUMO openGap's rate of adapting the headway (1/s)
  grace: 2.0               # a plan whose lane change SUMO has not done this long after t_end is given up (s)
  assertive: 1.0           # SUMO's lcAssertive for an AV on an OK plan: LC2013 divides the gaps it requires by it (-)
  batch_interval: 0.1      # the RSU takes the pending requests together this often (s); 0.5 discharged less (docs)
  fallback_distance: 200.0 # an AV still without its lane change this close to the closure merges by SUMO's model (m);
                           # 40 m (the plan-once arms') left AVs to merge from the lane's end: share 1.0 collapsed (docs)
hv:                        # human drivers: SUMO's Krauss model and its lane-change model (LC2013 / SL2015)
  accel: 2.0               # (m/s^2)
  decel: 4.0               # (m/s^2)
  emergency_decel: 9.0     # (m/s^2)
  tau: 1.5                 # headway (s)
  min_gap: 3.0             # standstill gap (m)
  sigma: 0.5               # driver imperfection (-), SUMO's default
  max_speed: 33.0          # desired speed (m/s)
  length: 5.0              # (m)
  width: 1.8               # (m)
