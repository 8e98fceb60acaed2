description: >
  Planar revolute-prismatic-revolute arm: a 1.0 m link to the prismatic joint,
  whose variable is the extension (m) along the second link, and a 0.5 m last link.
type: planar_serial
params:
  lengths: [1.0, 1.0, 0.5]
  joints: RPR
