description: >
  Planar three-revolute arm of the thesis's chapter-7 UVMS (§7.1, Listing 3):
  links 2.0, 2.0 and 2.15 m (2.15 m for the last link reproduces the end-effector
  pose of Eq. 7.1 from the listed initial joints).
type: planar_serial
params:
  lengths: [2.0, 2.0, 2.15]
  joints: RRR
