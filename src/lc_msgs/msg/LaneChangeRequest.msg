# Scenario event: a vehicle must change lane; the RSU plans for it.
std_msgs/Header header   # stamp = simulation time at which the request is made
uint64 request_id        # unique per request (a random per-run prefix and a counter); the plan echoes it
uint32 vehicle_id        # id of AV_LC
int8 target_lane         # lane index AV_LC must move to
float64 t0               # decision time (s, simulation time)
bool replan              # a replan of this vehicle's active lane change from the state at t0 (receding horizon)
float64 latency          # a replan's answer applies at t0 + latency (s of sim time); the simulator waits for it there
bool cancel              # plan once: the vehicle gave up its active plan at t0; the RSU drops its commitment, answers CANCELLED
lc_msgs/Signature auth   # the vehicle side's signature (lc_ros.v2x_auth); empty when unsigned
