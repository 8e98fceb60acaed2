# A spatial scene (6-DOF vehicle, UR5 arm, task chain) for the review's 3D drawing smoke test.
version: 1
name: "spatial smoke test"
screw_system: spatial
time: {step: 0.01, duration: 2.0}
chains:
  - {name: v1, library: vehicle_6dof, variables: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6], initial: [0, 0, -5, 0, 0, 0]}
  - {name: m1, library: ur5, base: v1, mount: {x: 1.5, z: 0.4},
     variables: [q_m1, q_m2, q_m3, q_m4, q_m5, q_m6], initial: [0.1, -1.0, 1.2, -0.5, 0.4, 0.2]}
  - {name: t, library: task_cartesian, end: m1, variables: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]}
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
  q_t1: {generator: const}
  q_t2: {generator: const}
  q_t3: {generator: const}
  q_t4: {generator: const}
  q_t5: {generator: const}
  q_t6: {generator: const}
