description: >
  Spatial vehicle as a virtual chain of six 1-DOF joints: translations x, y, z
  along the inertial axes (m), then roll, pitch, yaw (rad) with the SNAME
  convention (thesis Eq. 3.6: R = Rz(yaw) Ry(pitch) Rx(roll)). Its end link is
  the vehicle body frame.
type: vehicle_spatial
