# Scale on SUMO (docs/SUMO.md): the paper's lane change inside a 1000-vehicle target lane (70 km
# at the warm-up's spacing) with a third lane of SUMO's own traffic (about 700 vehicles), stepped
# by SUMO from t0; the RSU plans from the vehicles within its selection radius (`paretolane bench graph --scenario sumo_scale --planner-set selection_radius=1000`).
# Every other key as in scenario_default.yaml; every key and its range: `paretolane scenario --schema`.
name: sumo_scale
seed: 1                      # seed of every random choice (-)
dt: 0.1                      # simulation step (s)
duration: 330.0              # simulation end time (s): the road is built to hold every vehicle until then
backend: sumo                # traffic engine from t0 (-)
target_lane:
  vehicles: 1000             # vehicles on the target lane (-)
  penetration: 0.5           # share of AVs (-)
lane_change:
  t0: 300.0                  # decision time (s)
  front_number: 500          # AV_LC changes in behind this vehicle (-)
sumo:
  segment_length: 1000.0     # length of each edge of the built road (m)
  extra_lanes: 1             # lanes beyond the target lane (-)
  background_density: 10.0   # vehicles per km on it at t0 (veh/km)
