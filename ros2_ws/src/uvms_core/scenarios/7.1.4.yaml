# Thesis §7.1.4: a closed end-effector path of 46 s, orientation constant,
# large enough to force vehicle motion near the q_m2 singularity; the thesis
# reports two mobile episodes, 5.55-7.98 s and 10.67-13.10 s, but gives no
# path. Designed here: a closed cubic spline through five offsets from the
# start pose. It first stretches the wrist away from the arm base along
# u = (0.643, 0.766) (2.14 m by 6 s: q_m2 reaches the entry threshold at
# 5.6 s), keeps going outward more slowly (3.0 m along u by 11.5 s: after the
# first episode has brought the vehicle 0.3 m closer, q_m2 falls to the
# threshold again at 10.7 s), then swings back through (1.8, 1.0) and
# (0.5, 1.0) in (u, u-perpendicular) metres at 23 s and 34.5 s to the start
# at 46 s. Episodes: 5.60-8.05 and 10.68-13.12 s (smooth switching),
# 5.64-8.08 and 10.80-13.23 s (abrupt). Mobile state: vehicle secondary,
# q_m2 ramped to the safety limit in 3 s; entry 0.1 rad and exit 0.745 rad
# (not given).
extends: 7.1.1.yaml
name: "7.1.4 closed trajectory with hybrid states"
time: {step: 0.01, duration: 46.0, integrator: euler}
task:
  q_t1:
    generator: spline
    relative: true
    times: [0.0, 6.0, 11.5, 23.0, 34.5, 46.0]
    positions: [0.0, 1.376, 1.929, 0.3914, -0.4445, 0.0]
  q_t2:
    generator: spline
    relative: true
    times: [0.0, 6.0, 11.5, 23.0, 34.5, 46.0]
    positions: [0.0, 1.6392, 2.298, 2.0218, 1.026, 0.0]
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
    protect: {above: 0.0}         # the elbow singularity the mobile state avoids
