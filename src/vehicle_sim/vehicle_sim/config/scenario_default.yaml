# The paper's default scenario (§V.A): 20 vehicles, 50 % AVs alternating, warm-up to
# t0 = 300 s; AV_LC beside the gap between vehicles 10 and 11 at 20 m/s, 20 m ahead of
# vehicle 11; two collided vehicles stand 100 m ahead of AV_LC in its lane.
# Every key and its allowed range: `paretolane scenario --schema`.
name: paper_default
seed: 1                      # seed of every random choice (-)
dt: 0.1                      # simulation step (s)
duration: 500.0              # simulation end time (s)
target_lane:
  vehicles: 20               # vehicles on the target lane (-)
  penetration: 0.5           # share of AVs (-)
  order: alternating         # alternating | random | explicit
  first_class: AV            # class of vehicle 1 with order=alternating
  lead_speed: 25.0           # constant speed of vehicle 1 (m/s)
  initial_speed: 25.0        # speed of every vehicle at t = 0 (m/s)
  initial_spacing: 70.0      # front-to-front spacing at t = 0 (m)
warmup:
  window: 30.0               # trailing window of the convergence check (s)
  speed_tolerance: 0.05      # max |v - lead speed| in the window (m/s)
  spacing_tolerance: 0.5     # max change of any spacing in the window (m)
lane_change:
  t0: 300.0                  # decision time (s)
  front_number: 10           # AV_LC changes in behind this vehicle (-)
  speed: 20.0                # AV_LC's speed at t0 (m/s)
  distance_to_follower: 20.0 # x_AV_LC - x_11 at t0 (m)
  obstacle_distance: 100.0   # x_obstacle - x_AV_LC at t0 (m)
  obstacle_count: 2          # collided vehicles ahead of AV_LC (-)
  lane_width: 3.5            # D0 (m)
  insertion_rule: t_start    # t0 | t_start | lateral_overlap: when vehicle 11 starts to follow AV_LC
  insertion_lateral_offset: 1.5  # |y| from which it does, with lateral_overlap (m)
  arrival_offset: 0.05        # given back to its car-following model at t_end once this near the lane centre (m)
  arrival_heading: 0.01       # ... and this straight (rad); until then the tracker holds the lane centre
  stage1_leader: obstacle    # obstacle | target_leader: whom AV_LC follows on IDM before t_start
fault:                       # the world departs from the RSU's prediction (vehicle_sim/faults.py); none: it does not
  kind: none                 # none | leader_brakes | aggressive_follower | upstream_joiner | stopped_ahead | origin_leader_brakes
  brake_after: 1.0           # leader_brakes: the vehicle ahead of the gap (origin_leader_brakes: of AV_LC) brakes this long after t_start (s)
  brake_decel: 6.0           # leader_brakes: at this deceleration (m/s^2)
  brake_duration: 2.0        # leader_brakes: for this long, then holds its speed (s)
  follower_desired_speed: 35.0   # aggressive_follower: the first follower's desired speed (m/s)
  follower_accel_factor: 2.0     # aggressive_follower: times its class's maximum acceleration (-)
  follower_headway_factor: 0.5   # aggressive_follower: times its time headway (AV) or reaction time (HV) (-)
  join_after: 1.0                # upstream_joiner: from t0 to the ramp vehicle's entering the target lane (s)
  join_speed: 35.0               # upstream_joiner: its speed on the ramp and desired speed (m/s)
  join_gap: 30.0                 # upstream_joiner: its net gap behind vehicle 11 as it enters (m; 11 at its t0 speed)
  joiner_class: AV               # upstream_joiner: AV (IDM) | HV (LCM), nominal values, no noise
  stopped_after: 1.0             # stopped_ahead: from t_start to a broken-down car's appearing in the target lane (s)
  stopped_gap: 80.0              # stopped_ahead: its net gap ahead of AV_LC then (m)
  origin_gap: 30.0               # origin_leader_brakes: net gap of the vehicle ahead of AV_LC in its lane at t0 (m)
