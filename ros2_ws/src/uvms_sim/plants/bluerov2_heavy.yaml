# Default parameters of the dynamic plant (uvms_sim.dynamics): a BlueROV2 Heavy (8 thrusters).
#
# Sources:
#   [Wu18] C.-J. Wu, "6-DoF Modelling and Control of a Remotely Operated Vehicle", Master's thesis,
#          Flinders University, 2018 (BlueROV2 Heavy identified in an immersion tank): rigid-body
#          data, thruster layout (Table 4.2), added mass and damping.
#   [vB22] M. von Benzon, F. F. Sorensen, E. Uth, J. Jouffroy, J. Liniger, S. Pedersen, "An Open-Source
#          Benchmark Simulator: Control of a BlueROV2 Underwater Robot", J. Mar. Sci. Eng. 10(12):1898,
#          2022 (the same Fossen model; Table A1 writes the thruster layout as rotations of one locus).
#   [BR]   Blue Robotics, T200 thruster public performance data (reverse thrust at 16 V: 4.1 kgf).
#   [F21]  T. I. Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed., Wiley 2021.
# Values marked "choice" have no published counterpart; docs/dynamic-plant.md explains them.
#
# Vectors are given in the body frame named by vehicle.body_frame: "frd" (x forward, y starboard,
# z down, as [Wu18] publishes them) is converted to the scene's body frame (x forward, y port,
# z up; the world z axis points up) by negating y and z.

internal_step: 0.001            # s, integration (and low-level control) step; choice

environment:
  gravity: 9.81                 # m/s^2, standard gravity
  water_density: 1000.0         # kg/m^3, fresh water of the [Wu18] tank tests
  current:
    velocity: [0.0, 0.0, 0.0]   # m/s, world frame (x, y, z of the scene); choice: no current
    ramp_time: 0.0              # s, the current grows linearly from 0 over this time (0: constant)

vehicle:
  body_frame: frd
  mass: 13.5                    # kg, [Wu18] (with the Heavy kit and battery)
  volume: 0.0134                # m^3, displaced volume, [Wu18] (B = rho g V)
  inertia: [0.26, 0.23, 0.37]   # kg m^2, I_x I_y I_z about the centre of gravity, [Wu18]
  centre_of_gravity: [0.0, 0.0, 0.0]     # m, r_g from the body origin, [Wu18]
  centre_of_buoyancy: [0.0, 0.0, -0.01]  # m, r_b (1 cm above r_g), [Wu18]
  # Added mass -X_udot, -Y_vdot, -Z_wdot (kg), -K_pdot, -M_qdot, -N_rdot (kg m^2), [Wu18]
  added_mass: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222]
  # Linear damping -X_u, -Y_v, -Z_w (N s/m), -K_p, -M_q, -N_r (N m s/rad), [Wu18]
  linear_damping: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]
  # Quadratic damping -X_u|u|, -Y_v|v|, -Z_w|w| (N s^2/m^2), -K_p|p|, -M_q|q|, -N_r|r| (N m s^2/rad^2), [Wu18]
  quadratic_damping: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5]

thrusters:
  # Positions (m) and unit thrust directions, body frame, [Wu18] Table 4.2 (= [vB22] Table A1):
  # four horizontal thrusters at 45 degrees, four vertical ones pushing up (-z in FRD).
  positions:
    - [0.156, 0.111, 0.085]
    - [0.156, -0.111, 0.085]
    - [-0.156, 0.111, 0.085]
    - [-0.156, -0.111, 0.085]
    - [0.120, 0.218, 0.0]
    - [0.120, -0.218, 0.0]
    - [-0.120, 0.218, 0.0]
    - [-0.120, -0.218, 0.0]
  directions:
    - [0.70710678, -0.70710678, 0.0]
    - [0.70710678, 0.70710678, 0.0]
    - [-0.70710678, -0.70710678, 0.0]
    - [-0.70710678, 0.70710678, 0.0]
    - [0.0, 0.0, -1.0]
    - [0.0, 0.0, -1.0]
    - [0.0, 0.0, -1.0]
    - [0.0, 0.0, -1.0]
  max_thrust: 40.0              # N per thruster, both ways: T200 reverse thrust at 16 V, 4.1 kgf [BR]
  time_constant: 0.1            # s, first-order thrust lag; choice (no published T200 figure)
  failures: []                  # scheduled faults, e.g. [{thruster: 2, at: 10.0}] (index from 0, s)

arms:
  # Planar thesis arms (no published inertia): each link a slender rod of this mass, centre of mass
  # at mid-link (1 kg: a 2 m aluminium tube of 40 mm x 1.5 mm, about 0.5 kg/m); URDF arms use the
  # masses and inertias of the URDF. Choices.
  planar_link_mass: 1.0         # kg
  joint_damping: 2.0            # N m s/rad (N s/m for prismatic joints), viscous; choice
  planar_torque_limit: 400.0    # N m (N for prismatic joints); URDF arms use the URDF effort limits

control:
  # PID with all three closed-loop poles at -bandwidth (Kp = 3 w^2, Kd = 3 w, Ki = w^3) on the
  # model-compensated acceleration; choices that track the thesis tasks (docs/dynamic-plant.md).
  vehicle_bandwidth: 4.0        # rad/s, vehicle pose loop (body frame)
  joint_bandwidth: 40.0         # rad/s, arm joint loops
  integral_limit: 2.0           # m/s^2 or rad/s^2, bound on each integral term's acceleration
