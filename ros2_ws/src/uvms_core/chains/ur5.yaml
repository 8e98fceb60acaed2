description: >
  Universal Robots UR5, six revolute joints, from the URDF shipped by the
  example-robot-data package (joint limits from the URDF).
type: urdf
params:
  file: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
  base_link: base_link
  tip_link: tool0
