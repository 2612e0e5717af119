# A scene SUMO makes (docs/SUMO.md): SUMO's own traffic from config/sumo/traffic.rou.xml on the
# 4 km road of config/sumo/road.*.xml; at t0 the vehicle "ego" becomes AV_LC and asks the RSU.
# Relative paths: from the working directory if there, else from this file's folder.
# Every other key as in scenario_default.yaml; every key and its range: `paretolane scenario --schema`.
name: sumo_native
dt: 0.1                      # simulation step (s)
duration: 140.0              # simulation end time (s)
backend: sumo                # traffic engine (-)
lane_change:
  t0: 60.0                   # decision time, SUMO's (s)
sumo:
  scene: sumo                # SUMO makes the scene at t0 (-)
  network: sumo/road.nod.xml # nodes of the road (-)
  edges: sumo/road.edg.xml   # its edges (-)
  route: e0 e1 e2 e3         # the edges the scene drives on, in order (-)
  routes: sumo/traffic.rou.xml  # SUMO's traffic (-)
  av_lc: ego                 # the SUMO vehicle that becomes AV_LC at t0 (-)
