description: >
  Spatial vehicle as a virtual chain of six 1-DOF joints: translations x, y, z
  along the inertial axes (m), then yaw, pitch, roll (rad) in that order, the
  SNAME convention of thesis Eq. 3.6 (R = Rz(yaw) Ry(pitch) Rx(roll)). Its end
  link is the vehicle body frame. Name the variables in this order.
type: vehicle_spatial
