description: >
  Virtual obstacle chain o (thesis §4.1.4): from the obstacle to the link that
  may collide, as distance and direction (planar polar, spatial spherical).
type: obstacle
