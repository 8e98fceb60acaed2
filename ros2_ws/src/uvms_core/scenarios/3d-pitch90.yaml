# Vehicle pitch at the roll-pitch-yaw singularity: the 3d-ur5-mobile scene with the hull
# pitched nose-down by exactly pi/2 (e.g. facing a vertical wall below it), where the yaw
# and roll axes of the vehicle chain coincide (Eq. 3.9 is singular); the end effector's own
# pitch starts 0.17 rad from pi/2 (wrist_3 at -1.4 rad). The vehicle is secondary (weighted
# pseudo-inverse, N_s 6x12): its chain loses one direction at pitch pi/2, the arm keeps N_s
# at full rank, and CLIK closes the task loop on the rotation log map, so guidance is
# unaffected. The path (choice) moves the tool 0.3 m, turns it 0.3 rad in yaw and takes its
# pitch reference 0.35 rad up, through pi/2, and back (tests/scenes3d checks the crossings
# and the conditioning of every solve).
extends: 3d-ur5-mobile.yaml
name: "3d vehicle pitched by pi/2 (RPY singularity), mobile, UR5 tracking a 3D path"
time: {step: 0.01, duration: 10.0, integrator: euler}
chains:
  - name: v1
    library: vehicle_6dof
    variables: [q_v1, q_v2, q_v3, q_v4, q_v5, q_v6]
    initial: [0.0, 0.0, -5.0, 0.2, 1.5707963267948966, 0.0]
  - name: m1
    library: ur5
    base: v1
    mount: {x: 1.2, z: -0.3, roll: 3.141592653589793}
    variables: [q_m1, q_m2, q_m3, q_m4, q_m5, q_m6]
    initial: [0.0, -1.2, 1.5, -1.9, 1.5708, -1.4]
  - name: t
    library: task_cartesian
    end: m1
    variables: [q_t1, q_t2, q_t3, q_t4, q_t5, q_t6]
task:
  q_t1: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0], positions: [0.0, 0.2, 0.0]}
  q_t2: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0], positions: [0.0, 0.2, 0.0]}
  q_t3: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0], positions: [0.0, -0.1, 0.0]}
  q_t4: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0], positions: [0.0, 0.3, 0.0]}
  q_t5: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0], positions: [0.0, 0.35, 0.0]}
  q_t6: {generator: linear_poly, relative: true, times: [0.0, 5.0, 10.0], positions: [0.0, 0.0, 0.0]}
