# Thesis §7.3.2: the §7.3.1 scene with a longer piece motion that needs the
# vehicles to move. Each UVMS switches on its own to a mobile state near its
# arm's q_m2 = 0 singularity: vehicle secondary (plain pseudo-inverse),
# q_m2 primary, ramped to the 0.78 rad safety limit in 3 s; back to
# stationary above the exit threshold. Reported episodes: UVMS1 31.32-33.76 s,
# UVMS2 17.81-20.24 s and 25.66-28.09 s. Not given by the thesis: the entry
# and exit thresholds and the weights (1). UVMS2 enters below 0.1 rad and
# leaves above 0.745 rad; UVMS1 enters below 0.19 rad and leaves above
# 0.76 rad. UVMS1 had 0.1/0.745 too, but library runs (tests/states) showed its
# q_m1_2 falling so fast before 31.3 s (condition number of N_s ~ 540 with the
# vehicle still stationary) that the Euler grasp error reached 2.7e-3 m in the
# last tick before the switch, above the 2e-3 m bound; entering one tick
# earlier (0.19 rad) keeps it at 1.1e-3 m and the exit at 0.76 rad keeps the
# episode's end within 0.05 s of the thesis.
extends: 7.3.1.yaml
name: "7.3.2 two UVMS with one arm each: task requiring vehicle motion"
time: {step: 0.01, duration: 34.0, integrator: euler}
task:
  # 0-5 s: turn -30 degrees; 5-22 s: 3.5 m down y; 22-29 s: 1.25 m back along x;
  # 29-34 s: turn back +30 degrees.
  q_t1: {generator: linear_poly, times: [0.0, 22.0, 29.0, 34.0], positions: [0.0, 0.0, -1.25, -1.25]}
  q_t2: {generator: linear_poly, times: [0.0, 5.0, 22.0, 34.0], positions: [0.0, 0.0, -3.5, -3.5]}
  q_t3: {generator: linear_poly, times: [0.0, 5.0, 29.0, 34.0], positions: [0.524, 0.0, 0.0, 0.524]}
systems:
  uvms1:
    states:
      mobile: {primary: [q_m1_2]}
  uvms2:
    states:
      mobile: {primary: [q_m2_2]}
events:
  - name: uvms1_near_singularity
    system: uvms1
    state: mobile
    enter: {variable: q_m1_2, below: 0.19}
    leave: {variable: q_m1_2, above: 0.76}
    ramp: {variable: q_m1_2, target: 0.78, duration: 3.0}
    protect: {above: 0.0}
    handover: {max_acceleration: 20.0}
  - name: uvms2_near_singularity
    system: uvms2
    state: mobile
    enter: {variable: q_m2_2, below: 0.1}
    leave: {variable: q_m2_2, above: 0.745}
    ramp: {variable: q_m2_2, target: 0.78, duration: 3.0}
    protect: {above: 0.0}
