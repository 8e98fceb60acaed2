# Thesis §7.1.1, third variant: vehicle secondary with a weighted pseudo-inverse
# (Eq. 6.1). The thesis gives weight 1 to the arm joints and a "large" weight to
# the vehicle without the number; 100 is chosen here (the value §7.1.2 uses),
# which keeps the run close to the stationary one.
extends: 7.1.1.yaml
name: "7.1.1 straight-line task, vehicle secondary (weighted pseudo-inverse)"
systems:
  uvms1:
    states:
      stationary:
        primary: []
        weights: {q_v1: 100.0, q_v2: 100.0, q_v3: 100.0}
