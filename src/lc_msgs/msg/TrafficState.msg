# Every vehicle of the simulation at one simulation step.
std_msgs/Header header   # stamp = simulation time of this step
VehicleState[] vehicles
