# Thesis §7.1.2, case a: the vehicle turns 30 degrees in 10 s during the §7.1.1
# task, yaw imposed; the arm stays clear of singularities (thesis Fig. 44).
# Profile not given by the thesis: quintic 0 -> +0.5236 rad over 0-10 s.
extends: 7.1.1.yaml
name: "7.1.2 case a: 30-degree vehicle turn during the task"
task:
  q_v3:
    generator: linear_poly
    times: [0.0, 10.0, 32.0]
    positions: [0.0, 0.5236, 0.5236]
