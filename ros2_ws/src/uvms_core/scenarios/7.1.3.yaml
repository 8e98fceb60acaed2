# Thesis §7.1.3: joint q_m2 locks at 19 s during the §7.1.1 task. From then on
# q_m2 is primary with a constant reference (its value at the lock) and the
# vehicle joins the secondary variables: five unknowns for three equations,
# weighted pseudo-inverse. The thesis tuned the weights for little sway, some
# surge and yaw comparable to the arm joints without giving numbers; these
# (x 10, y 1000, yaw 1, arm 1) keep sway below 5 mm in re-simulation.
extends: 7.1.1.yaml
name: "7.1.3 joint lock at 19 s"
systems:
  uvms1:
    states:
      joint_fault:
        primary: [q_m2]
        weights: {q_v1: 10.0, q_v2: 1000.0, q_v3: 1.0, q_m1: 1.0, q_m3: 1.0}
faults:
  - {at: 19.0, lock: q_m2, system: uvms1, state: joint_fault}
