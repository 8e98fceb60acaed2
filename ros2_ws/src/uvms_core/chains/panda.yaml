description: >
  Franka Emika Panda, seven revolute joints, from the URDF shipped by the
  example-robot-data package (joint limits from the URDF).
type: urdf
params:
  file: package://example-robot-data/robots/panda_description/urdf/panda.urdf
  base_link: panda_link0
  tip_link: panda_link8
