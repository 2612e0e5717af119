# Every vehicle of the simulation at one simulation step.
std_msgs/Header header   # stamp = simulation time of this step
VehicleState[] vehicles
lc_msgs/Signature auth   # the simulator's signature over the bytes before it (lc_ros.state_cdr); empty when unsigned
