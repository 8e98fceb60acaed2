# Thesis §7.1.2, case b, solution (i): a 0.78 rad turn in 10 s drives the arm
# to the q_m2 = 0 singularity with a stationary vehicle. The vehicle position is
# made secondary with weight 100 (arm joints 1), yaw stays imposed; q_m2 then
# crosses the singularity and the vehicle moves continuously (thesis Fig. 45c).
# Yaw profile not given: quintic 0 -> +0.78 rad over 0-10 s reproduces the
# reported switching time of solution (ii).
extends: 7.1.1.yaml
name: "7.1.2 case b: 0.78 rad turn, weighted pseudo-inverse"
task:
  q_v3:
    generator: linear_poly
    times: [0.0, 10.0, 32.0]
    positions: [0.0, 0.78, 0.78]
systems:
  uvms1:
    states:
      stationary:
        primary: [q_v3]
        weights: {q_v1: 100.0, q_v2: 100.0}
