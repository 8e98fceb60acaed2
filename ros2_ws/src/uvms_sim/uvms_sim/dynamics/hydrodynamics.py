"""Hydrodynamic and hydrostatic loads on the vehicle (Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, 2011 / 2nd ed. 2021: hydrostatics, hydrodynamic added mass
and damping, ocean currents).

Body-frame equations of motion of the vehicle with the arm reactions in the rigid-body part
(Fossen's relative-velocity form for an irrotational ocean current):

    M_RB ν̇ + C_RB(ν) ν + M_A ν̇_r + C_A(ν_r) ν_r + D(ν_r) ν_r + g(η) = τ,

ν = [u v w p q r] (m/s, rad/s), ν_r = ν − ν_c with ν_c = [ᵛR_I v_c; 0] the body-frame current of
the world-frame current velocity v_c (m/s). For a current constant in the world frame
ν̇_c = [−ω × ν_c,1; 0], so M_A ν̇_r = M_A ν̇ − M_A ν̇_c: M_A joins the mass matrix and
:func:`hydrodynamic_wrench` returns everything else as a body wrench at the body origin:

    τ_hyd = M_A ν̇_c − C_A(ν_r) ν_r − D(ν_r) ν_r.

- M_A = diag(−X_u̇, −Y_v̇, −Z_ẇ, −K_ṗ, −M_q̇, −N_ṙ) (positive numbers, kg and kg m²);
- C_A(ν_r) ν_r = [ω_r × a₁; v_r × a₁ + ω_r × a₂] with [a₁; a₂] = M_A ν_r (Fossen,
  skew-symmetric: ν_rᵀ C_A(ν_r) ν_r = 0, so it does no work);
- D(ν_r) ν_r = (D_l + D_q |ν_r|) ν_r, diagonal linear and quadratic damping (Fossen),
  so ν_rᵀ D(ν_r) ν_r ≥ 0;
- g(η): weight W = m g at r_g and buoyancy B = ρ g ∇ at r_b, world z up (the scene's frame):
  ``restoring_wrench`` returns −g(η) = [f_W + f_B; r_g × f_W + r_b × f_B] with
  f_W = ᵛR_I [0 0 −W], f_B = ᵛR_I [0 0 B] (Fossen's g(η), in a frame-free form). Its
  potential is U = W z_g − B z_b (world heights of r_g and r_b, m; :func:`restoring_potential`).

Planar scenes (the thesis's chapter-7 scenes keep a constant depth and move in the horizontal
plane) use the surge–sway–yaw subset (DOFs 0, 1, 5): the same formulas with w = p = q = 0; the
restoring forces act out of that plane and drop out.
"""

from __future__ import annotations

import numpy as np

from uvms_core.kinematics.screws import cross
from uvms_sim.dynamics.parameters import PlantParameters

PLANAR_DOFS = np.array([0, 1, 5])
"""Rows of the surge–sway–yaw subset in [u v w p q r]."""


def coriolis_added_mass(added_mass: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
    """C_A(ν_r) ν_r for a diagonal M_A (6-vector, N and N m)."""
    a = added_mass * nu_r
    v, w = nu_r[:3], nu_r[3:]
    return np.concatenate([cross(w, a[:3]), cross(v, a[:3]) + cross(w, a[3:])])


def damping(plant: PlantParameters, nu_r: np.ndarray) -> np.ndarray:
    """D(ν_r) ν_r = (D_l + D_q |ν_r|) ν_r (6-vector, N and N m)."""
    vehicle = plant.vehicle
    return (vehicle.linear_damping + vehicle.quadratic_damping * np.abs(nu_r)) * nu_r


def hydrodynamic_wrench(plant: PlantParameters, nu: np.ndarray, current_body: np.ndarray) -> np.ndarray:
    """τ_hyd = M_A ν̇_c − C_A(ν_r) ν_r − D(ν_r) ν_r (6-vector body wrench at the origin, N and N m).

    ``nu``: body twist [v; ω]; ``current_body``: ᵛR_I v_c (m/s).
    """
    nu_r = nu - np.concatenate([current_body, np.zeros(3)])
    current_rate = np.concatenate([-cross(nu[3:], current_body), np.zeros(3)])
    added = plant.vehicle.added_mass
    return added * current_rate - coriolis_added_mass(added, nu_r) - damping(plant, nu_r)


def restoring_wrench(plant: PlantParameters, rotation: np.ndarray) -> np.ndarray:
    """−g(η): weight and buoyancy as a body wrench at the origin (N, N m); ``rotation`` is ^IR_v."""
    down = rotation.T @ np.array([0.0, 0.0, -1.0])
    f_weight, f_buoyancy = plant.weight * down, -plant.buoyancy * down
    vehicle = plant.vehicle
    return np.concatenate([f_weight + f_buoyancy, cross(vehicle.centre_of_gravity, f_weight)
                           + cross(vehicle.centre_of_buoyancy, f_buoyancy)])


def restoring_potential(plant: PlantParameters, rotation: np.ndarray, position: np.ndarray) -> float:
    """U = W z_g − B z_b (J): potential of :func:`restoring_wrench` (world z up)."""
    z_g = position[2] + (rotation @ plant.vehicle.centre_of_gravity)[2]
    z_b = position[2] + (rotation @ plant.vehicle.centre_of_buoyancy)[2]
    return float(plant.weight * z_g - plant.buoyancy * z_b)
