"""Vehicle kinematics in SNAME notation (thesis §3.1, Eqs. 3.1–3.9).

η = [x y z φ θ ψ] (inertial position in m, roll-pitch-yaw in rad), ν = [u v w p s r]
(body-fixed linear and angular velocity; the pitch rate is called s in the thesis).  The
vehicle sub-chain (:func:`~.subchains.vehicle_6dof`) uses the variables [x y z ψ θ φ], whose
rates are η̇; these helpers convert between η̇ and ν.
"""
from __future__ import annotations

import numpy as np

from .errors import require_finite


def body_rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """^vR_I of Eq. 3.6 (inertial → body), equal to (Rz(ψ) Ry(θ) Rx(φ))ᵀ."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.array([[cp * ct, sp * ct, -st],
                     [-sp * cf + cp * st * sf, cp * cf + sp * st * sf, sf * ct],
                     [sp * sf + cp * st * cf, -cp * sf + sp * st * cf, cf * ct]])


def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """J_o of Eq. 3.7: ν₂ = J_o η̇₂ with η̇₂ = [φ̇ θ̇ ψ̇]."""
    cf, sf, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    return np.array([[1.0, 0.0, -st], [0.0, cf, sf * ct], [0.0, -sf, cf * ct]])


def euler_rate_matrix_inverse(phi: float, theta: float) -> np.ndarray:
    """J_o⁻¹ (Eq. 3.9 with the (1,1) bracket entry corrected from 1 to cθ, DIGEST §1.1).

    Singular at θ = ±π/2.
    """
    cf, sf, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    return np.array([[ct, sf * st, cf * st], [0.0, cf * ct, -sf * ct], [0.0, sf, cf]]) / ct


def eta_rate_from_body(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """η̇ = J_v⁻¹ ν (Eq. 3.8), returned in SNAME order [ẋ ẏ ż φ̇ θ̇ ψ̇]."""
    eta = require_finite("eta", eta)
    nu = require_finite("nu", nu)
    phi, theta, psi = eta[3:]
    return np.concatenate([body_rotation(phi, theta, psi).T @ nu[:3], euler_rate_matrix_inverse(phi, theta) @ nu[3:]])


def vehicle_chain_rates(eta_rate: np.ndarray) -> np.ndarray:
    """Reorder SNAME η̇ = [ẋ ẏ ż φ̇ θ̇ ψ̇] into the vehicle chain's variable order [ẋ ẏ ż ψ̇ θ̇ φ̇]."""
    return np.asarray(eta_rate, dtype=float)[[0, 1, 2, 5, 4, 3]]
