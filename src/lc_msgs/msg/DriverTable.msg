# Every vehicle's true driver parameters, as the simulator drives it (vehicle_sim, latched,
# once when the scene is built at t0): what a replay needs to know the drivers a run had,
# drawn ones included. A table of ids x names, row-major.
std_msgs/Header header
uint32[] ids          # vehicle ids, as in TrafficState
string[] names        # parameter names (vehicle_sim.parameters.DriverParams fields; units there)
float64[] values      # len(ids) * len(names): values[i * len(names) + j] is names[j] of ids[i]
string engine         # the traffic engine that drove them (the scenario's backend: builtin, sumo): a replay predicts it
