# Command from the tracker to AV_LC's actuators (kinematic bicycle model, paper eq. 12).
std_msgs/Header header   # stamp = simulation time of the state the command answers
uint32 vehicle_id        # id of AV_LC
float64 acceleration     # longitudinal acceleration (m/s^2)
float64 steering_angle   # front-wheel steering angle (rad, positive = left)
