description: >
  Virtual grasp chain r (thesis §4.1.2): the pose of an end effector in the
  frame of the grasped piece; constant while the grasp holds.
type: grasp
