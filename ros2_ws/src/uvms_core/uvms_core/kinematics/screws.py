"""Screws, twists, screw transformations and finite screw displacements.

Conventions (thesis §3.3, App. A):

* Plücker / twist coordinates are ordered ``[ω; v] = [ωx ωy ωz | vx vy vz]`` (Eq. 3.19,
  A.1–A.3, A.9).  ``v`` is the velocity of the body point instantaneously coincident with
  the origin of the frame in which the screw is written ("screw at origin").
* A planar screw system (λ = 3) keeps the rows ``[ωz; vx; vy]`` (Eqs. C.8, C.19, C.22);
  a spatial one (λ = 6) keeps all six rows.  All computations are done with 6-vectors and
  4×4 homogeneous transforms; a :class:`ScrewSystem` only selects rows, like the Kast
  ``system`` mask (§5.4.2).
* Units: metres, radians, seconds.  Revolute magnitudes are rad/s, prismatic m/s.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .errors import ChainDefinitionError


@dataclass(frozen=True)
class ScrewSystem:
    """Screw system of order λ: the rows of ``[ωx ωy ωz vx vy vz]`` that are kept."""

    name: str
    rows: tuple[int, ...]

    @property
    def order(self) -> int:
        """λ, the order of the screw system (3 planar, 6 spatial)."""
        return len(self.rows)


PLANAR = ScrewSystem("planar", (2, 3, 4))
SPATIAL = ScrewSystem("spatial", (0, 1, 2, 3, 4, 5))


def screw_system(name: str | ScrewSystem) -> ScrewSystem:
    """Return the :class:`ScrewSystem` called ``"planar"``/``"xy_plane"`` or ``"spatial"``."""
    if isinstance(name, ScrewSystem):
        return name
    key = name.lower()
    if key in ("planar", "xy_plane", "plane"):
        return PLANAR
    if key in ("spatial", "space", "3d"):
        return SPATIAL
    raise ChainDefinitionError(f"unknown screw system {name!r} (use 'planar' or 'spatial')")


def skew(x: np.ndarray) -> np.ndarray:
    """S(x) with S(x)·y = x × y (notation of Eq. 3.20); works on (...,3) arrays."""
    x = np.asarray(x, dtype=float)
    out = np.zeros(x.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -x[..., 2], x[..., 1]
    out[..., 1, 0], out[..., 1, 2] = x[..., 2], -x[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -x[..., 1], x[..., 0]
    return out


def unit(v: npt.ArrayLike, what: str = "axis") -> np.ndarray:
    """Normalise a 3-vector, raising :class:`ChainDefinitionError` for a zero or non-finite one."""
    v = np.asarray(v, dtype=float).reshape(3)
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n < 1e-12:
        raise ChainDefinitionError(f"{what} {v.tolist()} cannot be normalised")
    return v / n


def rodrigues(axis: npt.ArrayLike, theta: float) -> np.ndarray:
    """Rotation by ``theta`` about the unit ``axis`` (Eq. A.7, sign-corrected as in DIGEST §1.5).

    R = cθ I + (1 − cθ) s sᵀ + sθ S(s); the printed A.7 has wrong signs on three sine terms.
    """
    s = unit(axis)
    k = skew(s)
    return np.eye(3) + np.sin(theta) * k + (1.0 - np.cos(theta)) * (k @ k)


def homogeneous(rotation: npt.ArrayLike | None = None, translation: npt.ArrayLike | None = None) -> np.ndarray:
    """4×4 homogeneous transform ``[[R, p], [0, 1]]``."""
    out = np.eye(4)
    if rotation is not None:
        out[:3, :3] = rotation
    if translation is not None:
        out[:3, 3] = np.asarray(translation, dtype=float).reshape(3)
    return out


def translation(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    """Pure translation transform (m)."""
    return homogeneous(None, (x, y, z))


def rot_x(a: float) -> np.ndarray:
    """Rotation matrix about x by ``a`` rad."""
    return rodrigues((1.0, 0.0, 0.0), a)


def rot_y(a: float) -> np.ndarray:
    """Rotation matrix about y by ``a`` rad."""
    return rodrigues((0.0, 1.0, 0.0), a)


def rot_z(a: float) -> np.ndarray:
    """Rotation matrix about z by ``a`` rad."""
    return rodrigues((0.0, 0.0, 1.0), a)


def planar_pose(x: float, y: float, psi: float) -> np.ndarray:
    """Homogeneous transform of a planar pose (x, y in m, heading ψ in rad)."""
    return homogeneous(rot_z(psi), (x, y, 0.0))


def inverse_transform(t: np.ndarray) -> np.ndarray:
    """Inverse of a homogeneous transform: ``[[Rᵀ, −Rᵀp], [0, 1]]`` (works on (...,4,4))."""
    out = np.zeros_like(t)
    rt = np.swapaxes(t[..., :3, :3], -1, -2)
    out[..., :3, :3] = rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rt, t[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def revolute_screw(axis: npt.ArrayLike, point: npt.ArrayLike) -> np.ndarray:
    """Normalised screw of a revolute joint, ``[s; s_o × s]`` (Eq. A.3 with h = 0, A.4)."""
    s = unit(axis)
    return np.concatenate([s, np.cross(np.asarray(point, dtype=float).reshape(3), s)])


def prismatic_screw(axis: npt.ArrayLike) -> np.ndarray:
    """Normalised screw of a prismatic joint, ``[0; s]`` (Eq. A.3 with h = ∞, A.5)."""
    return np.concatenate([np.zeros(3), unit(axis)])


def screw_transform(t: np.ndarray) -> np.ndarray:
    """6×6 screw transformation ``^iT_j = [[R, 0], [S(p)R, R]]`` from a 4×4 ``^iA_j`` (Eq. 3.20/A.12)."""
    r, p = t[:3, :3], t[:3, 3]
    out = np.zeros((6, 6))
    out[:3, :3] = r
    out[3:, 3:] = r
    out[3:, :3] = skew(p) @ r
    return out


def transform_screws(t: np.ndarray, screws: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Apply Eq. A.12 to screws without forming 6×6 matrices.

    ``t`` is (...,4,4) and ``screws`` (...,6) (broadcast); returns ``[Rω; Rv + p × Rω]``.
    """
    r = t[..., :3, :3]
    p = t[..., :3, 3]
    w = np.einsum("...ij,...j->...i", r, screws[..., :3])
    v = np.einsum("...ij,...j->...i", r, screws[..., 3:])
    if out is None:
        out = np.empty(np.broadcast_shapes(w.shape[:-1] + (6,), screws.shape))
    out[..., :3] = w
    out[..., 3:] = v + cross(p, w)
    return out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b on (...,3) arrays (np.cross is slow for small batches)."""
    if a.ndim == 1 and b.ndim == 1:  # one pair: Python floats beat array ops at this size
        a0, a1, a2 = a.tolist()
        b0, b1, b2 = b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def screw_displacement(screw: np.ndarray, magnitude: float) -> np.ndarray:
    """Finite screw displacement exp(ξ̂ q) of a revolute (|ω| = 1, h = 0) or prismatic (ω = 0) screw.

    Eqs. A.6–A.8 with the corrected A.7: ``A = [[R(θ), d s + (I − R) s_o], [0, 1]]``.
    """
    return ScrewExponentials(np.asarray(screw, dtype=float).reshape(1, 6)).evaluate(np.array([magnitude]))[0]


class ScrewExponentials:
    """Batched finite screw displacements for a fixed set of joint screws (Eqs. A.6–A.8).

    With S = S(ω), s_o = ω × v the point of a revolute axis nearest the origin and d the
    direction of a prismatic joint, the corrected A.7/A.8 give

        exp(ξ̂ q) = I + sin q · [[S, −S s_o], [0, 0]] + (1 − cos q) · [[S², −S² s_o], [0, 0]] + q · [[0, d], [0, 0]],

    so one evaluation for all joints is a single batched (1×3)·(3×16) product with bases
    pre-computed once per set of screws.
    """

    def __init__(self, screws: np.ndarray) -> None:
        screws = np.asarray(screws, dtype=float).reshape(-1, 6)
        w = screws[:, :3]
        wn = np.linalg.norm(w, axis=1)
        revolute = wn > 0.5
        if np.any(revolute & (np.abs(wn - 1.0) > 1e-9)) or np.any(~revolute & (wn > 1e-12)):
            raise ChainDefinitionError("joint screws must be normalised revolute (|ω| = 1) or prismatic (ω = 0)")
        if np.any(revolute & (np.abs(np.einsum("ij,ij->i", w, screws[:, 3:])) > 1e-9)):
            raise ChainDefinitionError("revolute joint screws must have zero pitch (ω · v = 0)")
        n = len(screws)
        k = skew(w)
        k2 = k @ k
        point = np.where(revolute[:, None], np.cross(w, screws[:, 3:]), 0.0)
        basis = np.zeros((n, 3, 4, 4))
        basis[:, 0, :3, :3] = k
        basis[:, 0, :3, 3] = -np.einsum("nij,nj->ni", k, point)
        basis[:, 1, :3, :3] = k2
        basis[:, 1, :3, 3] = -np.einsum("nij,nj->ni", k2, point)
        basis[:, 2, :3, 3] = np.where(revolute[:, None], 0.0, screws[:, 3:])
        self._basis = basis.reshape(n, 3, 16)
        self._coef = np.empty((n, 1, 3))
        self._eye = np.eye(4).reshape(1, 1, 16)
        self._out = np.empty((n, 1, 16))

    def evaluate(self, q: np.ndarray) -> np.ndarray:
        """Return the (F,4,4) displacements for magnitudes ``q`` (rad or m); the array is reused."""
        c = self._coef
        np.sin(q, out=c[:, 0, 0])
        np.cos(q, out=c[:, 0, 1])
        np.subtract(1.0, c[:, 0, 1], out=c[:, 0, 1])
        c[:, 0, 2] = q
        np.matmul(c, self._basis, out=self._out)
        self._out += self._eye
        return self._out.reshape(-1, 4, 4)


def rotation_vector(r: np.ndarray) -> np.ndarray:
    """Axis-angle vector θ·s of a rotation matrix (log map of SO(3)), robust near 0 and π.

    Pinocchio's ``log3``: θ = arccos((tr R − 1)/2) ∈ [0, π], s from the skew part of R
    (from its symmetric part near θ = π, where the skew part vanishes).
    """
    return pin.log3(r)


def pose_error(t_a: np.ndarray, t_b: np.ndarray) -> np.ndarray:
    """Pose difference of frame b with respect to frame a, both given in the same reference frame.

    Returns ``[log(R_b R_aᵀ); p_b − p_a]`` (rotation vector in rad, then m), the six-vector used
    for circuit closure errors (a circuit is closed when both paths give the same pose).
    """
    return np.concatenate([rotation_vector(t_b[:3, :3] @ t_a[:3, :3].T), t_b[:3, 3] - t_a[:3, 3]])


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles (rad) to (−π, π] (needed by CLIK errors, DIGEST §1.10)."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


def zyx_angles(r: np.ndarray) -> tuple[float, float, float]:
    """SNAME roll-pitch-yaw (φ, θ, ψ) of ``R = Rz(ψ) Ry(θ) Rx(φ)`` (transpose of Eq. 3.6).

    θ = atan2(−r₃₁, √(r₁₁² + r₂₁²)) ∈ [−π/2, π/2], ψ = atan2(r₂₁, r₁₁), φ = atan2(r₃₂, r₃₃).  At the
    representation singularity θ = ±π/2 (Eq. 3.9) only φ ∓ ψ is defined (r₁₂ = sin(φ − ψ),
    r₂₂ = cos(φ − ψ) at +π/2; r₁₂ = −sin(φ + ψ), r₂₂ = cos(φ + ψ) at −π/2), so there φ = 0 and
    ψ = atan2(−r₁₂, r₂₂) for both signs; this branch is taken when cos θ < 1e-8, where the
    regular formulas would divide rounding noise by cos θ.  Either branch reproduces R to
    ~1e-8; code that needs the pose exactly works with the rotation matrix (pose_error).
    """
    cos_theta = float(np.hypot(r[0, 0], r[1, 0]))
    theta = float(np.arctan2(-r[2, 0], cos_theta))
    if cos_theta < 1e-8:
        return 0.0, theta, float(np.arctan2(-r[0, 1], r[1, 1]))
    psi = float(np.arctan2(r[1, 0], r[0, 0]))
    phi = float(np.arctan2(r[2, 1], r[2, 2]))
    return phi, theta, psi
