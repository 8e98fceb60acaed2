# Thesis §7.1.4: a closed end-effector path of 46 s, orientation constant,
# large enough to force vehicle motion near the q_m2 singularity. The thesis
# does not give the path: a closed cubic spline through four offsets from the
# start pose is used here (the second waypoint stretches the arm beyond the
# reach of its first two links). Mobile state: vehicle secondary, q_m2 ramped
# to the safety limit in 3 s; entry 0.1 rad and exit 0.745 rad (not given).
extends: 7.1.1.yaml
name: "7.1.4 closed trajectory with hybrid states"
time: {step: 0.01, duration: 46.0, integrator: euler}
task:
  q_t1:
    generator: spline
    relative: true
    times: [0.0, 11.5, 23.0, 34.5, 46.0]
    positions: [0.0, 2.0, 0.0, -1.5, 0.0]
  q_t2:
    generator: spline
    relative: true
    times: [0.0, 11.5, 23.0, 34.5, 46.0]
    positions: [0.0, 1.0, 2.0, 1.0, 0.0]
systems:
  uvms1:
    states:
      mobile:
        primary: [q_m2]           # vehicle secondary with q_m1, q_m3 (Moore-Penrose)
events:
  - name: q_m2_near_singularity
    system: uvms1
    state: mobile
    enter: {variable: q_m2, below: 0.1}
    leave: {variable: q_m2, above: 0.745}
    ramp: {variable: q_m2, target: 0.78, duration: 3.0}
