# expect-key: chains[1].params.file
# expect-reason: missing.urdf: cannot read the file: No such file or directory
version: 1
name: "7.1.1 straight-line task, stationary vehicle"
description: >
  The end effector moves 2.2 m along the inertial x axis in 8 s and back,
  twice (0-32 s), orientation constant, while the vehicle holds its pose and
  the arm solves the task (thesis Figs. 38-43).
screw_system: planar
time: {step: 0.01, duration: 32.0, integrator: euler}

chains:
  - name: v1
    library: vehicle_ppr
    variables: [q_v1, q_v2, q_v3]
    initial: [0.0, 0.0, 0.0]
  - name: m1
    type: urdf
    params: {file: arms/missing.urdf, base_link: base, tip_link: tool}
    base: v1
    mount: {x: 2.65}              # l_v3: vehicle reference point to arm base (Listing 3)
    variables: [q_m1, q_m2, q_m3]
  - name: t
    library: task_cartesian
    end: m1                       # closes the circuit at the end effector
    variables: [q_t1, q_t2, q_t3] # initial pose closed from the arm: (3.935576, 3.682089, 1.570796)

systems:
  uvms1:
    vehicle: v1
    arms: [m1]
    states:
      stationary: {primary: [q_v1, q_v2, q_v3]}   # vehicle holds its pose, the arm solves
    initial_state: stationary

primary: [q_t1, q_t2, q_t3]       # the task is imposed in every state

task:
  q_v1: {generator: const}
  q_v2: {generator: const}
  q_v3: {generator: const}
  q_t1:
    generator: linear_poly        # quintic rest-to-rest per segment, stops at each end
    relative: true                # positions are offsets from the initial value
    times: [0.0, 8.0, 16.0, 24.0, 32.0]
    positions: [0.0, 2.2, 0.0, 2.2, 0.0]
  q_t2: {generator: const}
  q_t3: {generator: const}

clik_gains: {q_t1: 100.0, q_t2: 100.0, q_t3: 10.0}   # K_p of Eqs. 7.2-7.3 (1/s)
