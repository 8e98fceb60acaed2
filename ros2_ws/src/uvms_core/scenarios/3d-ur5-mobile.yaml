# (b) The 3d-ur5-stationary scene with the vehicle mobile: the vehicle's six variables are
# secondary with the arm's, and the weighted pseudo-inverse (Eq. 6.1, N_s 6x12) shares the
# motion; the weights (choices) make vehicle translation 10x and vehicle rotation 100x
# "stiffer" than an arm joint, so the hull mostly translates and barely rotates. The path
# (choice) is longer than the arm could follow alone from its base: 1.0 m ahead, 0.5 m to
# port and 0.4 m down and back, with the same orientation changes as 3d-ur5-stationary.
extends: 3d-ur5-stationary.yaml
name: "3d-b one UVMS with a UR5, mobile vehicle (weighted pseudo-inverse), 3D end-effector path"
systems:
  uvms1:
    states:
      mobile:
        primary: []
        weights: {q_v1: 10.0, q_v2: 10.0, q_v3: 10.0, q_v4: 100.0, q_v5: 100.0, q_v6: 100.0}
    initial_state: mobile
task:
  q_t1: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0, 20.0], positions: [0.0, 1.0, 1.0, 0.0, 0.0]}
  q_t2: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0, 20.0], positions: [0.0, 0.0, 0.5, 0.5, 0.0]}
  q_t3: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0, 20.0], positions: [0.0, -0.2, -0.4, -0.2, 0.0]}
