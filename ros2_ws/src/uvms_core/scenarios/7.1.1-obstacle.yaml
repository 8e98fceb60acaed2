# Beyond the thesis's simulations: the §7.1.1 task with a point obstacle
# above the elbow (link 1's end, m1:1). The thesis designs the reconfiguration
# (§4.1.4, Eqs. 4.13-4.15 and 4.21, Fig. 29) but never simulates it. When the
# elbow comes closer than safe_distance, the mission adds the virtual obstacle
# chain o from the point to the elbow: its distance rho becomes primary and
# ramps out past clear_distance, and the vehicle becomes secondary (weighted
# pseudo-inverse, Eq. 4.21) so that the arm can keep the end effector on its
# path. Once clear, chain o is removed and the vehicle holds its new pose.
# The numbers (point, distances, weights) are this scenario's, not the thesis's.
extends: 7.1.1.yaml
name: "7.1.1 with an obstacle near the elbow (chain o added and removed)"
systems:
  uvms1:
    states:
      avoiding:
        primary: []                   # vehicle secondary: the arm alone cannot clear the obstacle
        weights: {q_v1: 10.0, q_v2: 10.0, q_v3: 100.0}
obstacles:
  - name: pillar
    position: [4.64, 0.75]            # m, 0.55 m above the elbow's highest point of the free run
    link: m1:1                        # the elbow
    safe_distance: 0.7
    clear_distance: 0.8
    chain: true
    clearing_time: 1.0
    system: uvms1
    state: avoiding
    protect_distance: 0.5             # m the elbow never comes closer than
