# Non-dominated set of the planner's last NSGA-II run (paper Fig. 9a).
std_msgs/Header header
uint64 request_id        # the LaneChangeRequest this front answers
uint32 vehicle_id        # id of AV_LC
float64[] j_lc           # per member: cost of AV_LC (dimensionless)
float64[] j_tf           # per member: cost of the target-lane followers (dimensionless)
float64[] wait           # per member: t_start - t0 (s)
float64[] duration       # per member: t_end - t_start (s)
float64[] v_end          # per member: final longitudinal speed (m/s)
float64[] distance       # per member: x_end - x_start (m)
int32 selected_index     # member chosen by the plan's selection rule (-1: none)
int32 baseline_index     # leftmost member, minimum J_LC (-1: none)
lc_msgs/Signature auth   # the RSU's signature (lc_ros.v2x_auth); empty when the RSU runs without keys
