# (a) One 6-DOF vehicle with one UR5 arm (example-robot-data URDF, chains/ur5.yaml),
# vehicle stationary: the end effector follows a 3D path in position and orientation and
# the six arm joints are solved (N_s 6x6, exact inverse, Eq. 3.33).
# Choices (no thesis counterpart): vehicle 5 m deep with a 0.2 rad heading; the arm hangs
# below the bow (mount 1.2 m ahead, 0.3 m down, rolled by pi so its base z points down);
# initial joints an elbow-up posture with the tool pointing down; the path is
# a 0.2 m x 0.15 m x 0.1 m box corner-to-corner with 0.3 rad of yaw, -0.2 rad of pitch and
# 0.25 rad of roll, quintic per segment (TrajLinearPoly); CLIK gains 50 1/s on position,
# 20 1/s on orientation (the orientation loop is closed on the rotation log map).
version: 1
name: "3d-a one UVMS with a UR5, stationary vehicle, 3D end-effector path"
screw_system: spatial
time: {step: 0.01, duration: 20.0, integrator: euler}

chains:
  - name: v1
    library: vehicle_6dof
    variables: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6]     # x y z (m), yaw pitch roll (rad)
    initial: [0.0, 0.0, -5.0, 0.2, 0.0, 0.0]
  - name: m1
    library: ur5
    base: v1
    mount: {x: 1.2, z: -0.3, roll: 3.141592653589793}
    variables: [q_m1, q_m2, q_m3, q_m4, q_m5, q_m6]
    initial: [0.0, -1.2, 1.5, -1.9, 1.5708, 0.0]
  - name: t
    library: task_cartesian
    end: m1
    variables: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]     # x y z (m), yaw pitch roll (rad); closed from m1

systems:
  uvms1:
    vehicle: v1
    arms: [m1]
    states:
      stationary: {primary: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6]}
    initial_state: stationary

primary: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]

task:
  q_v1: {generator: const}
  q_v2: {generator: const}
  q_v3: {generator: const}
  q_v4: {generator: const}
  q_v5: {generator: const}
  q_v6: {generator: const}
  # Offsets from the initial end-effector pose at 0, 5, 10, 15, 20 s.
  q_t1: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0, 20.0], positions: [0.0, 0.2, 0.2, 0.0, 0.0]}
  q_t2: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0, 20.0], positions: [0.0, 0.0, 0.15, 0.15, 0.0]}
  q_t3: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0, 20.0], positions: [0.0, 0.05, 0.1, 0.05, 0.0]}
  q_t4: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0, 20.0], positions: [0.0, 0.3, 0.3, 0.0, 0.0]}
  q_t5: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0, 20.0], positions: [0.0, 0.0, -0.2, -0.2, 0.0]}
  q_t6: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0, 20.0], positions: [0.0, 0.25, 0.0, 0.25, 0.0]}

clik_gains: {q_t1: 50.0, q_t2: 50.0, q_t3: 50.0, q_t4: 20.0, q_t5: 20.0, q_t6: 20.0}
