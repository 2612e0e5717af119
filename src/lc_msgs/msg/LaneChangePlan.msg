# The RSU's lane-change plan for AV_LC (paper §II-§IV).
uint8 STATUS_OK = 0           # a feasible plan was found
uint8 STATUS_INFEASIBLE = 1   # no candidate satisfied the constraints; see reason
uint8 STATUS_INVALID_INPUT = 2  # the traffic state or request could not be used; see reason
uint8 STATUS_ERROR = 3        # the planner failed unexpectedly; see reason
uint8 STATUS_CANCELLED = 4    # the lane change is dropped (receding horizon: before it began), or a cancel request's answer
uint8 STATUS_ABORTED = 5      # receding horizon: AV_LC returns to its lane along this plan's quintics
uint8 STATUS_EXPIRED = 6      # the request's traffic state is gone or will never come; ask again (see reason)
uint8 STATUS_REJECTED = 7     # the request queue refused it: too far ahead, its vehicle's share, queue full (see reason)
uint8 STATUS_HELD = 8         # merge sequencing: its slot is a gap behind the one beside it; ask again next batch (see reason)

uint8 SELECTION_MIN_NORM = 0     # front point closest to the origin (paper's tangent circle)
uint8 SELECTION_LEFTMOST = 1     # minimum J_LC ("existing algorithm" baseline)
uint8 SELECTION_WEIGHTED_SUM = 2 # minimum of J_LC + w * J_TF

std_msgs/Header header
uint64 request_id        # the LaneChangeRequest this plan answers (nodes act only on the answer to their request)
uint8 status
string reason            # human-readable reason for a status other than OK
uint32 vehicle_id        # id of AV_LC
float64 t0               # decision time (s)
float64 t_start          # execution point: start of the lateral manoeuvre (s)
float64 t_end            # end of the lane change (s)
float64 x_start          # longitudinal position at t_start (m)
float64 y_start          # lateral position at t_start (m)
# Quintic polynomials in tau = t - t_start (s): x(tau) = sum_k x_coeffs[k] * tau^k (paper eq. 9-11)
float64[6] x_coeffs      # longitudinal, m / s^k
float64[6] y_coeffs      # lateral, m / s^k
# Decision variables (paper §IV.C, discretised to 0.1)
float64 wait             # t_start - t0 (s)
float64 duration         # t_end - t_start (s)
float64 v_end            # final longitudinal speed (m/s)
float64 distance         # x_end - x_start (m)
float64 j_lc             # predicted cost of AV_LC (paper eq. 19, dimensionless)
float64 j_tf             # predicted cost of the target-lane followers (paper eq. 20, dimensionless)
uint8 selection          # one of SELECTION_*
float64 selection_weight # w of SELECTION_WEIGHTED_SUM (unused otherwise)
float64 planner_wall_time  # wall-clock time the planner took (s)
uint32 evaluations       # candidate trajectories evaluated
# The receding-horizon RSU (planner.yaml replan.interval > 0); a plan-once RSU leaves these at their defaults
uint32 revision          # 1 for a manoeuvre's first plan, +1 for each new one; a replan that keeps the plan repeats it
string action            # the replan's decision: plan, keep, switch, cancel, abort, brake, finish, none ("": plan once)
float64 effective_time   # sim time from which this answer applies (s): t0 + the request's latency
bool follow_after        # from t_end AV_LC follows the vehicle ahead on its own car-following model (no commands)
lc_msgs/Signature auth  # the RSU's signature (lc_ros.v2x_auth); empty when the RSU runs without keys
