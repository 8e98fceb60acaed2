# (c) One 6-DOF vehicle with two UR5 arms cooperating on one object (the spatial counterpart
# of thesis §7.2.1 / model C.3.2): the piece chain t has an imposed 3D motion, the grasp
# chains r1, r2 (end effector in the piece frame) are held constant under CLIK, the vehicle
# is stationary and the twelve arm joints are solved (N_s 12x12, two 6x6 blocks).
# Choices (no thesis counterpart): arms below the bow 0.45 m to port and starboard, rolled by
# pi (base z down), initial joints turned 0.5 rad towards each other with the tools pointing
# down; the piece frame starts between the two tool frames (rounded to 1 mm) and the grasps
# are closed from the arms' forward kinematics; piece motion 0.15 m ahead, 0.1 m up and
# 0.08 m to port with 0.2 rad yaw, 0.15 rad pitch, -0.2 rad roll and back (quintic per
# segment); CLIK gains 50 1/s on grasp position, 20 1/s on grasp orientation.
version: 1
name: "3d-c one UVMS with two UR5 arms move one object in 3D"
screw_system: spatial
time: {step: 0.01, duration: 15.0, integrator: euler}

chains:
  - name: v1
    library: vehicle_6dof
    variables: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6]
    initial: [0.0, 0.0, -5.0, 0.0, 0.0, 0.0]
  - name: m1
    library: ur5
    base: v1
    mount: {x: 1.2, y: 0.45, z: -0.3, roll: 3.141592653589793}
    variables: [q_m1_1, q_m1_2, q_m1_3, q_m1_4, q_m1_5, q_m1_6]
    initial: [0.5, -1.2, 1.5, -1.9, 1.5708, 0.0]
  - name: m2
    library: ur5
    base: v1
    mount: {x: 1.2, y: -0.45, z: -0.3, roll: 3.141592653589793}
    variables: [q_m2_1, q_m2_2, q_m2_3, q_m2_4, q_m2_5, q_m2_6]
    initial: [-0.5, -1.2, 1.5, -1.9, 1.5708, 0.0]
  - name: t
    library: task_cartesian
    variables: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]      # piece pose: x y z (m), yaw pitch roll (rad)
    initial: [1.745, -0.095, -5.754, 0.0, 0.0, 0.0]
  - name: r1
    library: grasp_relative
    base: t
    end: m1
    variables: [q_r1_1, q_r1_2, q_r1_3, q_r1_4, q_r1_5, q_r1_6]   # closed from m1
  - name: r2
    library: grasp_relative
    base: t
    end: m2
    variables: [q_r2_1, q_r2_2, q_r2_3, q_r2_4, q_r2_5, q_r2_6]   # closed from m2

systems:
  uvms1:
    vehicle: v1
    arms: [m1, m2]
    states:
      stationary: {primary: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6]}
    initial_state: stationary

primary: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6,
          q_r1_1, q_r1_2, q_r1_3, q_r1_4, q_r1_5, q_r1_6,
          q_r2_1, q_r2_2, q_r2_3, q_r2_4, q_r2_5, q_r2_6]

task:
  q_v1: {generator: const}
  q_v2: {generator: const}
  q_v3: {generator: const}
  q_v4: {generator: const}
  q_v5: {generator: const}
  q_v6: {generator: const}
  q_t1: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0], positions: [0.0, 0.15, 0.15, 0.0]}
  q_t2: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0], positions: [0.0, 0.0, 0.08, 0.0]}
  q_t3: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0], positions: [0.0, 0.1, 0.1, 0.0]}
  q_t4: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0], positions: [0.0, 0.2, 0.2, 0.0]}
  q_t5: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0], positions: [0.0, 0.0, 0.15, 0.0]}
  q_t6: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0, 15.0], positions: [0.0, -0.2, 0.0, 0.0]}
  q_r1_1: {generator: const}
  q_r1_2: {generator: const}
  q_r1_3: {generator: const}
  q_r1_4: {generator: const}
  q_r1_5: {generator: const}
  q_r1_6: {generator: const}
  q_r2_1: {generator: const}
  q_r2_2: {generator: const}
  q_r2_3: {generator: const}
  q_r2_4: {generator: const}
  q_r2_5: {generator: const}
  q_r2_6: {generator: const}

clik_gains: {q_r1_1: 50.0, q_r1_2: 50.0, q_r1_3: 50.0, q_r1_4: 20.0, q_r1_5: 20.0, q_r1_6: 20.0,
             q_r2_1: 50.0, q_r2_2: 50.0, q_r2_3: 50.0, q_r2_4: 20.0, q_r2_5: 20.0, q_r2_6: 20.0}
