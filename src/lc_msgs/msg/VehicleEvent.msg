# Something a vehicle did on its own: the simulator's watchdog going on without a late input
# (vehicle_sim.lockstep: a silent RSU, a silent tracker, the car driving itself, settled again).
std_msgs/Header header   # stamp = simulation time of the step it happened before
uint32 vehicle_id        # id of the vehicle (AV_LC)
string text              # what happened and why, in words
