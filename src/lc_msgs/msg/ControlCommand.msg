# Command from the tracker to AV_LC's actuators (kinematic bicycle model, paper eq. 12).
uint8 GUARD_NONE = 0        # the tracker's command as it is
uint8 GUARD_SAFE_SPEED = 1  # bounded by the onboard safety layer's safe speed (vehicle_sim/onboard_guard.py)
uint8 GUARD_EMERGENCY = 2   # the layer brakes at the emergency deceleration

std_msgs/Header header   # stamp = simulation time of the state the command answers
uint32 vehicle_id        # id of AV_LC
float64 acceleration     # longitudinal acceleration (m/s^2), after the onboard safety layer
float64 steering_angle   # front-wheel steering angle (rad, positive = left)
float64 planned_acceleration  # the tracker's command before the layer (m/s^2)
uint8 guard              # GUARD_*: whether and how the layer overrode the plan's command
uint32 guard_vehicle_id  # with guard != GUARD_NONE: the vehicle ahead it acted on
float64 guard_gap        # with guard != GUARD_NONE: net gap to that vehicle (m)
lc_msgs/Signature auth   # the vehicle's own signature (in-vehicle: only its key is taken); empty when unsigned
