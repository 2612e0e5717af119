# The RSU's gap advice to an AV in the open lane: open a gap for a lane changer ahead of it
# (rsu_planner/merge_advice.py), sent with the changer's OK plan at a lane drop.
uint8 STATUS_INVITE = 0                 # vehicle_id is asked to keep the gap below to changer_id until `until`
uint8 STATUS_NO_FOLLOWER = 1            # nobody in the open lane behind the changer
uint8 STATUS_NOT_AV = 2                 # the changer's follower is a human driver (humans stay uncontrolled)
uint8 STATUS_CHANGER_GONE = 3           # the changer is not in the traffic state
uint8 STATUS_CHANGER_NOT_IN_ORIGIN = 4  # the changer is not in its origin lane

std_msgs/Header header   # stamp = the traffic state the advice was decided from
uint64 request_id        # the changer's request whose OK plan it serves
uint32 changer_id        # the lane changer the gap is for
uint32 vehicle_id        # the vehicle behind the changer in the open lane (0: none)
uint8 status             # one of STATUS_*
float64 time_headway     # to keep to the changer as if it were its leader (s)
float64 space_headway    # net gap at standstill (m)
float64 until            # sim time the advice holds to (s)
float64 max_decel        # the hardest braking the advice may cost it (m/s^2)
lc_msgs/Signature auth   # the RSU's signature (lc_ros.v2x_auth); empty when the RSU runs without keys
