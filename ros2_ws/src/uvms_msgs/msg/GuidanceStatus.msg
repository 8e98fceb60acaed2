# Outcome of one guidance tick, published on /uvms/guidance_status.

uint32 FLAG_DAMPED=1             # damped least squares was used (near-singular N_s)
uint32 FLAG_RANK_DEFICIENT=2     # N_s lost rank
uint32 FLAG_HOLD=4               # guidance held the last safe reference
uint32 FLAG_STALE_INPUT=8        # an input topic was older than its timeout
uint32 FLAG_NONFINITE_INPUT=16   # an input contained NaN or infinity
uint32 FLAG_INVALID_INPUT=32     # an input was refused: a joint beyond its limits, a refused task-reference sample
uint32 FLAG_GUARD_CROSSING=64    # the planned reference reaches a value an operating state protects (message says which)

std_msgs/Header header
uint32 chain_revision            # revision of the active chain used for this tick
float64 solve_time               # wall time of the solve (s)
float64 condition_number         # 2-norm condition number of the secondary partition N_s
uint32 rank                      # numerical rank of N_s
float64 closure_residual         # max circuit closure error from position kinematics (m or rad)
float64 velocity_residual        # norm of N qdot for the solved velocities
float64 task_error               # norm of the primary-variable error qd - q (m or rad)
float64 damping                  # damping factor used (0 when none)
uint32 flags                     # bitwise OR of the FLAG_ constants
string message                   # diagnostic text when a flag is set
