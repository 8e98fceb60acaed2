description: >
  Planar vehicle as a virtual PPR chain (thesis §C.1.1): translations along the
  inertial x and y axes, then the yaw rotation about z. Variables x (m), y (m),
  yaw (rad). Its end link is the vehicle body frame at the yaw axis.
type: vehicle_planar
