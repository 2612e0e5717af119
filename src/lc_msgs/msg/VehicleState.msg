# State of one vehicle at the stamp of the enclosing TrafficState.
# Road frame: x along the road (m, increasing downstream), y lateral (m, 0 = centre
# of the lane change's origin lane, positive towards the target lane).

uint8 ROLE_HV = 0      # human-driven vehicle, Longitudinal Control Model (paper eq. 1-4)
uint8 ROLE_AV = 1      # automated vehicle, Intelligent Driver Model (paper eq. 5-8)
uint8 ROLE_AV_LC = 2   # the automated vehicle that changes lane
uint8 ROLE_OBSTACLE = 3  # stopped vehicle (e.g. the collided vehicles ahead of AV_LC)

uint32 id          # vehicle id, unique within a run
int8 lane          # lane index (0 = target lane, 1 = AV_LC's origin lane)
uint8 role         # one of ROLE_*
float64 x          # longitudinal position of the vehicle centre (m)
float64 y          # lateral position of the vehicle centre (m)
float64 heading    # course angle to the road axis (rad)
float64 v          # speed (m/s)
float64 a          # longitudinal acceleration (m/s^2)
float64 jerk       # longitudinal jerk (m/s^3)
float64 length     # vehicle length (m)
float64 width      # vehicle width (m)
