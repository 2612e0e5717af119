# Two lane changers on SUMO (docs/PLANNER.md, "Many lane changes"): the paper's scene with a
# second AV 30 m behind AV_LC in its lane, beside the next gap (vehicles 11 and 12); both ask
# the RSU at t0, which plans AV_LC first (furthest along) and the second in the world AV_LC's
# committed plan makes. Run it over the node graph: `paretolane demo --scenario sumo_two_lane_changers`.
# Every other key as in scenario_default.yaml; every key and its range: `paretolane scenario --schema`.
name: sumo_two_lane_changers
duration: 330.0              # simulation end time (s)
backend: sumo                # traffic engine from t0 (-)
lane_change:
  more_lane_changers: [30.0] # the second AV's distance behind AV_LC, front to front (m)
