# LTV-MPC tracker of AV_LC (paper §III.B.2, eq. 12-15). Units on every key.
sample_time: 0.1            # controller period and discretisation step (s)
wheelbase: 2.8              # l, rear to front axle (m)
prediction_horizon: 20      # N_p, predicted steps (-): 2 s at 0.1 s
control_horizon: 10         # N_c, free input moves (-); held constant after
weights:
  x: 2.0                    # state error weight, longitudinal position (1/m^2)
  y: 200.0                  # state error weight, lateral position (1/m^2)
  heading: 200.0            # state error weight, heading (1/rad^2)
  v: 5.0                    # state error weight, speed (s^2/m^2)
  accel_increment: 1.0      # input increment weight, acceleration (s^4/m^2)
  steer_increment: 200.0    # input increment weight, steering angle (1/rad^2)
  accel_deviation: 0.01     # input deviation from the reference, acceleration (s^4/m^2)
  steer_deviation: 0.1      # input deviation from the reference, steering angle (1/rad^2)
  slack: 100000.0           # rho, weight of the relaxation factor epsilon (-)
bounds:
  accel_min: -8.0           # (m/s^2), paper a_min
  accel_max: 8.0            # (m/s^2), paper a_max
  jerk_max: 8.0             # |da/dt| (m/s^3), paper j_max
  steer_max: 0.5            # |delta| (rad)
  steer_rate_max: 0.5       # |d delta/dt| (rad/s)
fallback:
  brake_decel: 3.0          # deceleration of the safe braking command (m/s^2)
guard:                      # onboard safety layer (vehicle_sim/onboard_guard.py): Gipps' safe speed to every vehicle ahead
  enabled: true             # bound every command by it (false: the plan's command as it is) (-)
  decel: 6.0                # b, braking the safe speed leaves room for (m/s^2)
  leader_decel: 6.0         # b_l, least braking assumed of a vehicle ahead; harder if seen braking harder (m/s^2)
  standstill_gap: 2.0       # s0, net gap kept to a standing vehicle ahead (m)
  emergency_decel: 9.0      # the hardest it brakes: a car's emergency deceleration (m/s^2)
osqp:
  max_iter: 4000            # OSQP iteration limit (-)
  eps_abs: 1.0e-5           # OSQP absolute tolerance (-)
  eps_rel: 1.0e-5           # OSQP relative tolerance (-)
  time_limit: 0.5           # wall time one solve may take, then the fallback (s); solves take ~1 ms, so a stop
                            # (SIGTERM) is never held longer than this by the solver
