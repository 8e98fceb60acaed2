# SET_POSITION_TARGET_LOCAL_NED through MAVROS (setpoint_raw/local): position, velocity,
# acceleration or force, yaw and yaw rate in one target; type_mask says which the vehicle ignores.
# Field names, types and order are those of MAVROS's mavros_msgs/PositionTarget, so the type and
# its hash match. MAVROS takes the values in ENU/FLU (REP 103) and converts them to NED itself.

std_msgs/Header header

uint8 coordinate_frame
uint8 FRAME_LOCAL_NED = 1
uint8 FRAME_LOCAL_OFFSET_NED = 7
uint8 FRAME_BODY_NED = 8
uint8 FRAME_BODY_OFFSET_NED = 9

uint16 type_mask
uint16 IGNORE_PX = 1        # position ignore flags
uint16 IGNORE_PY = 2
uint16 IGNORE_PZ = 4
uint16 IGNORE_VX = 8        # velocity ignore flags
uint16 IGNORE_VY = 16
uint16 IGNORE_VZ = 32
uint16 IGNORE_AFX = 64      # acceleration or force ignore flags
uint16 IGNORE_AFY = 128
uint16 IGNORE_AFZ = 256
uint16 FORCE = 512          # acceleration_or_force is a force
uint16 IGNORE_YAW = 1024
uint16 IGNORE_YAW_RATE = 2048

geometry_msgs/Point position          # m
geometry_msgs/Vector3 velocity        # m/s
geometry_msgs/Vector3 acceleration_or_force   # m/s^2 or N
float32 yaw                           # rad
float32 yaw_rate                      # rad/s
