# A BlueROV2-class vehicle with a 5-function arm (4 revolute joints + jaw), spatial scene.
# The arm geometry is Reach-Alpha-5-like and approximate (choice): check your arm's DH rows.
# The jaw (function 5) is no kinematic joint: the bridge sends it a fixed command.
version: 1
name: "BlueROV2 + 5-function arm, end-effector survey"
description: >
  The vehicle moves 0.2 m along the world x axis holding depth and heading; the end
  effector moves 0.2 m along x with it and 0.04 m up and back, the arm solving
  the rest (orientation of the end effector free).
screw_system: spatial
time: {step: 0.005, duration: 8.0, integrator: euler}

chains:
  - name: v1
    type: vehicle_spatial            # x, y, z (m, suite world, z up), yaw, pitch, roll (rad)
    variables: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6]
    initial: [0.0, 0.0, -2.0, 0.3, 0.0, 0.0]   # heading 0.3 rad (ENU: from east towards north)
  - name: m1
    type: dh_serial                  # base rotate, shoulder, elbow, wrist rotate (choice: approximate)
    params:
      rows:
        - {a: 0.020, alpha: 1.5707963, d: 0.046}
        - {a: 0.150, alpha: 0.0, d: 0.0}
        - {a: 0.020, alpha: 1.5707963, d: 0.0}
        - {a: 0.0, alpha: 0.0, d: 0.180}
    base: v1
    mount: {x: 0.20, z: -0.10, pitch: 1.5707963}   # arm base axis along the vehicle's forward x
    variables: [q_m1, q_m2, q_m3, q_m4]
    initial: [0.0, 0.6, 1.4, 0.0]
  - name: t
    type: task
    end: m1
    variables: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]

systems:
  uvms1:
    vehicle: v1
    arms: [m1]
    states:
      stationary: {primary: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6]}   # vehicle pose imposed
    initial_state: stationary

primary: [q_t1, q_t2, q_t3]          # end-effector position; its orientation is secondary

task:
  q_v1: {generator: linear_poly, relative: true, times: [0.0, 1.0, 6.0], positions: [0.0, 0.0, 0.2]}
  q_v2: {generator: const}
  q_v3: {generator: const}
  q_v4: {generator: const}
  q_v5: {generator: const}
  q_v6: {generator: const}
  q_t1: {generator: linear_poly, relative: true, times: [0.0, 1.0, 6.0], positions: [0.0, 0.0, 0.2]}
  q_t2: {generator: const}
  q_t3: {generator: linear_poly, relative: true, times: [0.0, 1.0, 3.5, 6.0], positions: [0.0, 0.0, 0.04, 0.0]}

clik_gains: {q_t1: 20.0, q_t2: 20.0, q_t3: 20.0}   # K_p of Eqs. 7.2-7.3 (1/s), task variables only
