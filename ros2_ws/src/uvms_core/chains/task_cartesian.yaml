description: >
  Virtual task (or piece) chain: the Cartesian pose of its end link in its base
  frame, planar x, y, yaw or spatial x, y, z, yaw, pitch, roll (thesis §A.3.2).
type: task
