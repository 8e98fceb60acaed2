# expect-key: time.step
# expect-reason: greater than 0
version: 1
name: negative step
screw_system: planar
time: {step: -0.01, duration: 2.0}
chains:
  - name: v1
    library: vehicle_ppr
    variables: [q_v1, q_v2, q_v3]
    initial: [0.0, 0.0, 0.0]
  - name: m1
    library: rrr_thesis_arm
    base: v1
    mount: {x: 2.65}
    variables: [q_m1, q_m2, q_m3]
    initial: [-0.1745, 2.0944, -0.3491]
  - name: t
    type: task
    end: m1
    variables: [q_t1, q_t2, q_t3]
systems:
  uvms1:
    vehicle: v1
    arms: [m1]
    states:
      stationary: {primary: [q_v1, q_v2, q_v3]}
    initial_state: stationary
primary: [q_t1, q_t2, q_t3]
task:
  q_v1: {generator: const}
  q_v2: {generator: const}
  q_v3: {generator: const}
  q_t1: {generator: linear_poly, relative: true, times: [0.0, 2.0], positions: [0.0, 0.5]}
  q_t2: {generator: const}
  q_t3: {generator: const}
clik_gains: {q_t1: 100.0, q_t2: 100.0, q_t3: 10.0}
