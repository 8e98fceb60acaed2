# Thesis §7.1.2, case b, solution (ii): hybrid operating states. Stationary
# while q_m2 stays clear of 0; below the entry threshold the vehicle position
# becomes secondary and q_m2 primary, ramped to 0.78 rad in 1 s; back to
# stationary above the exit threshold. The thesis reports one mobile episode,
# 7 s to 7.75 s. Not given by the thesis: entry 0.1 rad and exit 0.71 rad
# (these reproduce the reported times), mobile weights 100 on the vehicle.
extends: 7.1.1.yaml
name: "7.1.2 case b: 0.78 rad turn, hybrid stationary/mobile states"
task:
  q_v3:
    generator: linear_poly        # the turn of 7.1.2b-wpinv.yaml
    times: [0.0, 10.0, 32.0]
    positions: [0.0, 0.78, 0.78]
systems:
  uvms1:
    states:
      mobile:
        primary: [q_v3, q_m2]
        weights: {q_v1: 100.0, q_v2: 100.0}
events:
  - name: q_m2_near_singularity
    system: uvms1
    state: mobile
    enter: {variable: q_m2, below: 0.1}
    leave: {variable: q_m2, above: 0.71}
    ramp: {variable: q_m2, target: 0.78, duration: 1.0}
    protect: {above: 0.0}         # the elbow singularity the mobile state avoids
