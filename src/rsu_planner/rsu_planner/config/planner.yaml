# RSU planner parameters (paper §II-§IV). Units on every key; docs/PLANNER.md says why.
followers: 3                  # m, target-lane vehicles behind the gap in J_TF (-); the paper's Fig. 10 shows 3
selection_radius: 0.0         # m: plan from the vehicles within this of AV_LC along the road; 0 = every vehicle
                              # (a long or crowded road: the planner's cost does not grow with it)
settle_time: 4.0              # s predicted after the latest possible t_end, for every candidate alike
cost_horizon: fixed           # fixed: every cost sums t0 .. t0 + max wait + max duration + settle_time;
                              # plan_end: t0 .. t_end of each candidate, as eq. 19-20 print it
decisions:                    # decision variables, each on a 0.1 grid (paper §IV.C)
  wait: [0.0, 3.0]            # t_start - t0 (s)
  duration: [3.0, 8.0]        # t_end - t_start (s); see docs/PLANNER.md for why not 1-16 s
  v_end: [15.0, 30.0]         # final longitudinal speed (m/s)
  distance_offset: [-15.0, 15.0]  # x_end - x_start minus the natural distance T (v0 + v1)/2 + T^2 a0/12 (m)
costs:
  w_comfort: 0.3333333333     # weight of comfort (-); not given by the paper
  w_efficiency: 0.3333333333  # weight of efficiency (-); not given by the paper
  w_safety: 0.3333333333      # weight of safety (-); not given by the paper
  n_comfort: 8.0              # N_comfort (m/s^3), paper §V.A
  n_efficiency: 25.0          # N_efficiency (m/s), paper §V.A
  n_safety: 0.5               # N_safety (1/s), paper §V.A
  v_small: 0.1                # v_small in 1/(s^2 + v_small) (m^2); not given by the paper
  safety_sign: approaching    # approaching: lambda = 1 while the follower is faster than its leader;
                              # paper: lambda = 1 when v_leader - v >= 0, as eq. 18 prints it
  safety_form: paper          # paper: lambda (dv)^2 + 1/(s^2 + v_small) as eq. 18 prints it;
                              # ttc: lambda |dv| / s, in the 1/s of N_safety (docs/REPRODUCTION.md)
constraints:
  v_min: 5.0                  # (m/s), eq. 23
  v_max: 30.0                 # (m/s), eq. 23
  a_max: 8.0                  # |acceleration| (m/s^2), eq. 24
  j_max: 8.0                  # |jerk| (m/s^3), eq. 24
  distance_min: 20.0          # x_end - x_start lower bound (m), eq. 25
  distance_max: 300.0         # x_end - x_start upper bound (m), eq. 25
  ellipse_scale: 1.41421356   # ellipse semi-axes = scale * (length/2, width/2): sqrt(2) puts the corners on it
  ellipse_points: 24          # boundary samples per ellipse (-): over-estimates by <= 3.5 cm, inside safety_margin
  safety_margin: 0.05         # clearance required between collision ellipses (m); covers the estimate's <= 2 cm sampling error
  follower_decel_max: 4.0     # largest deceleration any of the m followers may be predicted to apply (m/s^2); below SUMO's
                              # 4.5 hard-braking decel, in the spirit of Autoware's expected_rear_deceleration; .inf = the paper
solver:
  population: 60              # NSGA-II population size (-); chosen by `paretolane study convergence`
  generations: 20             # NSGA-II generations (-): 99 % of the exhaustive hypervolume from generation 7
  seed: 1                     # random seed (-)
  optimizer: lean             # lean: pymoo's NSGA-II on plain arrays (rsu_planner.lean_nsga2); pymoo: its NSGA2 (the same run, slower)
prediction:                   # the RSU's own nominal driver model: what it assumes of drivers it only observes
                              # (docs/PLANNER.md); defaults = drivers.yaml's nominal values; launchers
                              # (demo, plan, experiments) set them from the simulator's classes unless told otherwise
  hv:                         # human drivers (LCM, eq. 1-4)
    max_accel: 5.0            # A (m/s^2)
    desired_speed: 33.0       # v_desire (m/s)
    decel: 4.0                # b (m/s^2)
    leader_decel: 4.0         # B (m/s^2)
    reaction_time: 1.0        # tau (s)
    jam_distance: 3.0         # standstill gap (m)
    emergency_decel: 9.0      # physical bound of the predicted deceleration (m/s^2)
    hard_braking_decel: 4.5   # hard-braking threshold of the predicted-braking report (m/s^2)
  av:                         # automated vehicles (IDM / ACC, eq. 5-8)
    model: acc                # acc | idm
    coolness: 0.99            # ACC coolness (-)
    max_accel: 0.73           # A (m/s^2)
    desired_speed: 31.0       # v0 (m/s); also AV_LC's, for its efficiency cost
    comfort_decel: 1.67       # b (m/s^2)
    time_headway: 1.6         # T (s)
    jam_distance: 2.0         # s_jam (m)
    s1: 0.0                   # s1 (m)
    delta: 4.0                # exponent (-)
    emergency_decel: 9.0      # (m/s^2)
    hard_braking_decel: 4.5   # (m/s^2)
requests:                     # the request queue (rsu_planner/request_queue.py, docs/ROBUSTNESS.md)
  horizon: 10.0               # latest t0 taken past the newest traffic state (s); later ones are REJECTED at once
  queue_entries: 100          # distinct (vehicle, lane, t0) waiting for their state at most (-)
  vehicle_share: 10           # of those, held by one vehicle at most (-); a full queue evicts the largest holder's latest
merge:                        # merge sequencing at a lane drop (rsu_planner/merge_coordinator.py, docs/WORKZONE.md)
  order: none                 # none: each request planned as it comes; zipper: one changer per gap, front to back, the rest HELD; fifo: every pending one planned
  time_headway: 1.6           # the changers' time headway in a gap, and the advice's to its changer (s): the AVs'
  jam_distance: 2.0           # the changers' standstill gap in a gap (m)
  advice_space_headway: 2.0   # gap advice: the standstill gap the invited AV keeps to the changer (m)
  advice_grace: 2.0           # gap advice holds to the plan's t_end plus this (s)
replan:                       # the receding-horizon RSU (docs/PLANNER.md); interval 0 = plan once, the paper
  interval: 0.0               # sim time between replans while a lane change is active (s); 0 = plan once
  latency: 0.1                # sim time from the state a replan uses to the time it acts (s): fixed, deterministic
  generations: 9              # NSGA-II generations per warm-started replan (-): `paretolane bench replan` (docs/PLANNER.md)
  max_wall_ms: 0.0            # deployment cap on a replan's wall time (ms; 0 = none); off on simulation time (use_sim_time)
  fresh_share: 0.3            # share of a replan's first population drawn at random, the rest the last one moved (-)
  switch_margin: 0.05         # a feasible, safe new plan replaces a good active one if it costs this much less (-)
  unsafe_hysteresis: 2        # failed RSS checks in a row after which the active plan is given up (-)
  min_duration: 1.0           # shortest remaining duration of a replan during the lane change (s)
  abort_max_offset: 1.75      # largest lateral offset from the origin lane centre an abort starts from (m)
  abort_durations: [2.0, 3.0, 4.0]  # durations of the return to the origin lane, tried in order (s)
  abort_min_gap: 1.0          # least predicted net gap to the stopped vehicles on the way back (m)
safety_check:                 # RSS-style longitudinal check (Autoware's lane-change safety check, after RSS);
                              # Autoware's own sets are for urban speeds: at 25 m/s its execution set asks 75 m
  lookahead: 3.0              # predicted time of a plan checked, from the observed state (s)
  active_against: plan        # plan: the active plan fails where the world departs from its own prediction
                              # (its RSS margin prediction_tolerance below the planned one); rule: the RSS distance (Autoware)
  prediction_tolerance: 1.0   # active_against plan: the margin below the planned one that counts (m)
  prepare:                    # a new plan before the lane change starts
    rear_reaction_time: 0.5   # rear vehicle's reaction time (s)
    rear_safety_time_margin: 0.0  # added to the reaction time (s)
    rear_decel: 4.0           # braking the rear vehicle is expected to apply (m/s^2): follower_decel_max
    front_decel: 4.0          # braking the front vehicle may apply (m/s^2)
    longitudinal_distance_min: 2.0  # least net gap (m)
    longitudinal_velocity_delta_time: 0.0  # extra gap per m/s of the faster vehicle (s), Autoware's default 0
    lateral_distance_max: 2.0 # lateral distance within which a pair is checked (m)
  execution:                  # a new plan during the lane change
    rear_reaction_time: 0.5   # (s)
    rear_safety_time_margin: 0.0  # (s)
    rear_decel: 4.0           # (m/s^2)
    front_decel: 4.0          # (m/s^2)
    longitudinal_distance_min: 2.0  # (m)
    longitudinal_velocity_delta_time: 0.0  # (s)
    lateral_distance_max: 2.0 # (m)
  cancel:                     # the active plan (looser, as Autoware's allow_loose_check_for_cancel) and an abort
    rear_reaction_time: 0.3   # (s)
    rear_safety_time_margin: 0.0  # (s)
    rear_decel: 6.0           # (m/s^2)
    front_decel: 6.0          # (m/s^2)
    longitudinal_distance_min: 1.0  # (m)
    longitudinal_velocity_delta_time: 0.0  # (s)
    lateral_distance_max: 2.0 # (m)
selection:
  rule: min_norm              # min_norm (tangent circle) | leftmost (baseline) | weighted_sum
  weight: 1.0                 # weighted_sum: minimise J_LC + weight * J_TF (weight 0 = leftmost)
