# The peers of `paretolane experiment peers` (docs/REPRODUCTION.md, "Against the peers").
# Every key with its default, unit and range: paretolane/peers/settings.py (PEERS_SCHEMA).
mobil:
  politeness: [0.0, 0.5, 1.0]  # p of the MOBIL arms, one arm each (Kesting et al. 2007 use 0 .. 0.5) (-)
  safe_decel: 4.0              # b_safe: the new follower's hardest acceptable braking; the RSU's follower_decel_max (m/s^2)
  threshold: 0.1               # Δa_th: the least advantage worth a change (Kesting et al. 2007) (m/s^2)
  duration: 4.0                # the quintic lane change MOBIL's decision starts (s)
frenet:
  replan_every: 3              # steps between plans: the reactive planner's replanning_frequency default (0.3 s at 0.1 s) (-)
  horizon_steps: 60            # its time_steps_computation default: the plan's horizon in steps of dt (-)
  replan_longitudinal_deviation: 2.5  # farther along the road from its last plan, it plans from the car (Apollo's default) (m)
  replan_lateral_deviation: 0.5       # the same across the road (Apollo's default) (m)
  road_behind: 200.0           # road modelled behind the rearmost vehicle (m)
  road_ahead: 600.0            # road modelled beyond the foremost vehicle (m)
