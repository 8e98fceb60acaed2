"""Library of sub-chains (thesis §4.2 conventions, App. C models, §A.3.2 virtual chains).

A :class:`SubChain` is a serial chain with one base and one end-effector.  Its joints'
normalised screws are written in a frame coincident with its base, in the reference
configuration q = 0, and ``link_poses[k]`` is the pose of link k+1 (the link moved by joint
k+1) in the reference configuration; the last one is the end-effector frame.  Position
kinematics is the product of successive screw displacements (Eq. A.10):

    ^bA_k(q) = exp(ξ̂₁q₁) ⋯ exp(ξ̂_k q_k) · ^bA_k(0).

Virtual (Assur) chains (§A.3.2) additionally provide ``inverse``: the chain coordinates
that realise a given base-to-end pose, used to *monitor* closure variables (CLIK feedback
q_a of Eq. 7.3, obstacle distances) and to close scenes consistently.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Callable, Sequence

import numpy as np

from .errors import ChainDefinitionError
from .joints import Joint
from .screws import (
    ScrewExponentials,
    homogeneous,
    rot_x,
    rot_y,
    rot_z,
    transform_screws,
    translation,
    wrap_angle,
    zyx_angles,
)

InverseMap = Callable[[np.ndarray], np.ndarray]
PoseAxes = tuple[tuple[int | None, int | None, int | None], tuple[int | None, int | None, int | None]]
"""For a Cartesian pose chain: the joint index that translates along / rotates about each base axis
x, y, z (None where the chain has no such joint)."""


class ChainRole(str, Enum):
    """What a sub-chain models; the last four are virtual (Assur) chains (§A.3.2, §4.1)."""

    VEHICLE = "vehicle"    # virtual PPR / PPPS chain of the vehicle motion (§C.2), a real DOF set
    ARM = "arm"            # real manipulator
    TASK = "task"          # task / piece chain t
    GRASP = "grasp"        # relative end-effector-to-piece chain r
    OBSTACLE = "obstacle"  # obstacle-distance chain o (§4.1.4)
    ERROR = "error"        # error-representation chain (§A.4.2)

    @property
    def virtual(self) -> bool:
        """True for Assur chains (task, grasp, obstacle, error)."""
        return self in (ChainRole.TASK, ChainRole.GRASP, ChainRole.OBSTACLE, ChainRole.ERROR)


@dataclass(frozen=True)
class SubChain:
    """Serial sub-chain template (no name: the scene namespaces its variables).

    ``pose_axes`` marks a Cartesian pose chain (task, piece, grasp: translations along the
    base axes, then the orientation): its closure error can be fed back as a pose error
    (position difference and rotation log map) instead of through its joint coordinates,
    see :class:`~.integration.ClikIntegrator`.
    """

    joints: tuple[Joint, ...]
    link_poses: np.ndarray
    role: ChainRole = ChainRole.ARM
    inverse: InverseMap | None = None
    description: str = ""
    pose_axes: PoseAxes | None = None
    _exp: ScrewExponentials = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        poses = np.asarray(self.link_poses, dtype=float)
        if len(self.joints) == 0:
            raise ChainDefinitionError("a sub-chain needs at least one joint")
        if poses.shape != (len(self.joints), 4, 4):
            raise ChainDefinitionError(f"link_poses must have shape ({len(self.joints)}, 4, 4), got {poses.shape}")
        names = [j.name for j in self.joints]
        if len(set(names)) != len(names):
            raise ChainDefinitionError(f"duplicate joint names in sub-chain: {names}")
        object.__setattr__(self, "link_poses", poses)
        object.__setattr__(self, "_exp", ScrewExponentials(self.screws))

    @property
    def dof(self) -> int:
        """Number of 1-DOF joints (edges contributed to the motion graph)."""
        return len(self.joints)

    @property
    def names(self) -> list[str]:
        """Local variable names, base to end."""
        return [j.name for j in self.joints]

    @property
    def screws(self) -> np.ndarray:
        """(n,6) reference-configuration normalised screws in the base frame."""
        return np.array([j.screw for j in self.joints], dtype=float)

    def is_planar(self) -> bool:
        """True when every screw lies in the xy-plane subalgebra (ωx = ωy = vz = 0) and poses are planar."""
        s = self.screws
        p = self.link_poses
        return bool(np.allclose(s[:, [0, 1, 5]], 0.0) and np.allclose(p[:, 2, :3], [0, 0, 1])
                    and np.allclose(p[:, 2, 3], 0.0))

    def products(self, q: np.ndarray) -> np.ndarray:
        """Cumulative screw displacements exp(ξ̂₁q₁)⋯exp(ξ̂_k q_k), k = 1..n, as (n,4,4)."""
        e = self._exp.evaluate(np.asarray(q, dtype=float).reshape(self.dof))
        out = np.empty_like(e)
        acc = np.eye(4)
        for k in range(self.dof):
            acc = acc @ e[k]
            out[k] = acc
        return out

    def forward(self, q: np.ndarray) -> np.ndarray:
        """Poses of links 1..n in the base frame (Eq. A.10), as (n,4,4)."""
        return self.products(q) @ self.link_poses

    def end_pose(self, q: np.ndarray) -> np.ndarray:
        """End-effector pose ``^bA_e(q)`` in the base frame."""
        return self.forward(q)[-1]

    def with_limits(self, limits: Sequence[Sequence[float] | None]) -> "SubChain":
        """The same chain with joint k's limits replaced by ``limits[k]`` (None keeps them)."""
        if len(limits) != self.dof:
            raise ChainDefinitionError(f"{len(limits)} limit pairs for a chain of {self.dof} joints")
        joints = tuple(j if lim is None else replace(j, lower=float(lim[0]), upper=float(lim[1]))
                       for j, lim in zip(self.joints, limits))
        return replace(self, joints=joints)

    def local_screws(self, q: np.ndarray) -> np.ndarray:
        """Current normalised screws in the base frame (columns of J in Eq. A.15), as (n,6)."""
        prev = np.concatenate([np.eye(4)[None], self.products(q)[:-1]])
        return transform_screws(prev, self.screws)


# ---------------------------------------------------------------------------------------------
# planar chains (screw system xy_plane, App. C)

_Z = (0.0, 0.0, 1.0)
_X = (1.0, 0.0, 0.0)
_Y = (0.0, 1.0, 0.0)


def _identity_links(n: int) -> np.ndarray:
    return np.tile(np.eye(4), (n, 1, 1))


def _planar_cartesian_inverse(t: np.ndarray) -> np.ndarray:
    return np.array([t[0, 3], t[1, 3], np.arctan2(t[1, 0], t[0, 0])])


def planar_cartesian(role: ChainRole = ChainRole.TASK) -> SubChain:
    """Planar PPR chain (§C.1.1): translations x, y along the base axes (m), then rotation ψ (rad).

    End pose ``Trans(x, y) Rot_z(ψ)``.  Used for the planar vehicle (role VEHICLE, §C.2), the
    task/piece chain t, the grasp chains r (C.58, C.81) and the planar error chain (§A.4.2).
    Its screws at q are C.8: ``[[0, 0, 1], [1, 0, y], [0, 1, −x]]``.
    """
    joints = (Joint.prismatic("x", _X), Joint.prismatic("y", _Y), Joint.revolute("psi", _Z))
    return SubChain(joints, _identity_links(3), role, _planar_cartesian_inverse, "planar PPR (Cartesian)",
                    ((0, 1, None), (None, None, 2)))


def _planar_polar_inverse(t: np.ndarray) -> np.ndarray:
    alpha = np.arctan2(t[1, 3], t[0, 3])
    return np.array([alpha, np.hypot(t[0, 3], t[1, 3]), wrap_angle(np.arctan2(t[1, 0], t[0, 0]) - alpha)])


def planar_polar(role: ChainRole = ChainRole.OBSTACLE) -> SubChain:
    """Planar RPR chain (§A.3.2, polar): bearing α (rad), distance ρ (m), relative heading φ (rad).

    End pose ``Rot_z(α) Trans_x(ρ) Rot_z(φ)``; ρ is the monitored distance of the obstacle
    chain o (§4.1.4).  Singular at ρ = 0.
    """
    joints = (Joint.revolute("alpha", _Z), Joint.prismatic("rho", _X), Joint.revolute("phi", _Z))
    return SubChain(joints, _identity_links(3), role, _planar_polar_inverse, "planar RPR (polar)")


def planar_serial(lengths: Sequence[float], role: ChainRole = ChainRole.ARM,
                  limits: Sequence[tuple[float, float]] | None = None, kinds: str | None = None) -> SubChain:
    """Planar serial arm of revolute (``R``) and prismatic (``P``) joints; RRR by default (§C.1.2).

    Joint k sits at x = l₁ + … + l_{k−1} on the base x axis in the reference configuration
    (Table 14); link k's frame is at joint k+1 and the end-effector is l_n beyond the last
    joint, so the end point of an RRR arm is (Σ lᵢ c_{1..i}, Σ lᵢ s_{1..i}) — the corrected
    C.13.  A prismatic joint k slides along link k (the base x axis at q = 0, Eq. A.5): its
    variable (m) lengthens link k beyond lₖ.
    """
    lengths = [float(v) for v in lengths]
    kinds = (kinds or "R" * len(lengths)).upper()
    if len(kinds) != len(lengths) or set(kinds) - {"R", "P"}:
        raise ChainDefinitionError(f"joint kinds {kinds!r} must be one R or P per link of {lengths}")
    offsets = np.concatenate([[0.0], np.cumsum(lengths)])
    lim = list(limits) if limits is not None else [(-np.inf, np.inf)] * len(lengths)
    joints = tuple(
        Joint.revolute(f"q{k + 1}", _Z, (offsets[k], 0.0, 0.0), *lim[k]) if kind == "R"
        else Joint.prismatic(f"q{k + 1}", _X, *lim[k])
        for k, kind in enumerate(kinds)
    )
    links = np.array([translation(offsets[k + 1]) for k in range(len(lengths))])
    return SubChain(joints, links, role, None, f"planar {kinds} arm, links {lengths}")


# ---------------------------------------------------------------------------------------------
# spatial chains


def _cartesian_rpy_inverse(t: np.ndarray) -> np.ndarray:
    phi, theta, psi = zyx_angles(t[:3, :3])
    return np.array([t[0, 3], t[1, 3], t[2, 3], psi, theta, phi])


def spatial_cartesian_rpy(role: ChainRole = ChainRole.TASK) -> SubChain:
    """Spatial PPPS chain with SNAME roll-pitch-yaw (Eqs. 3.1–3.6): variables x, y, z, ψ, θ, φ.

    End pose ``Trans(x, y, z) Rz(ψ) Ry(θ) Rx(φ)``, i.e. ``^IR_v = (^vR_I)ᵀ`` of Eq. 3.6.  The
    spherical joint S is expanded as three revolute edges about z, y', x'' through the end
    point (yaw, pitch, roll).  Joint rates are η̇ (not the body velocity ν; see
    :mod:`.vehicle`).  Representation singularity at θ = ±π/2 (Eq. 3.9): the yaw and roll
    axes align, so the maps angles → pose and angle rates → twist stay smooth but their inverses
    do not.  Guidance never inverts them: CLIK feeds the pose error of a closed task/grasp
    chain back as a twist (rotation log map, :class:`~.integration.ClikIntegrator`), and a
    secondary vehicle chain at θ = ±π/2 only loses one of the twelve columns of a redundant
    N_s.  The inverse map here (monitoring, initial closure) takes φ = 0 at the singularity
    (:func:`~.screws.zyx_angles`).  The same chain is the 6-DOF vehicle (role VEHICLE),
    task/piece and grasp chains, and the 3P3R error chain.
    """
    joints = (Joint.prismatic("x", _X), Joint.prismatic("y", _Y), Joint.prismatic("z", _Z),
              Joint.revolute("psi", _Z), Joint.revolute("theta", _Y), Joint.revolute("phi", _X))
    return SubChain(joints, _identity_links(6), role, _cartesian_rpy_inverse, "spatial PPPS (x y z, SNAME ZYX)",
                    ((0, 1, 2), (5, 4, 3)))


def _spherical_inverse(t: np.ndarray) -> np.ndarray:
    p = t[:3, 3]
    alpha = np.arctan2(p[1], p[0])
    beta = np.arctan2(-p[2], np.hypot(p[0], p[1]))
    head = rot_z(alpha) @ rot_y(beta)
    phi, theta, psi = zyx_angles(head.T @ t[:3, :3])
    return np.array([alpha, beta, np.linalg.norm(p), psi, theta, phi])


def spatial_spherical(role: ChainRole = ChainRole.OBSTACLE) -> SubChain:
    """Spatial RRPS chain (§A.3.2, spherical): azimuth α, elevation β (rad), distance ρ (m), then S.

    End pose ``Rz(α) Ry(β) Trans_x(ρ) Rz(ψ) Ry(θ) Rx(φ)``; ρ is the obstacle distance.
    Singular at ρ = 0 and β = ±π/2.
    """
    joints = (Joint.revolute("alpha", _Z), Joint.revolute("beta", _Y), Joint.prismatic("rho", _X),
              Joint.revolute("psi", _Z), Joint.revolute("theta", _Y), Joint.revolute("phi", _X))
    return SubChain(joints, _identity_links(6), role, _spherical_inverse, "spatial RRPS (spherical)")


def vehicle_planar() -> SubChain:
    """Planar vehicle as a virtual PPR chain along the inertial axes (§C.2.1, Table 16)."""
    return planar_cartesian(ChainRole.VEHICLE)


def vehicle_6dof() -> SubChain:
    """6-DOF vehicle as a PPPS chain with SNAME angles (Eqs. 3.1–3.6, §C.2)."""
    return spatial_cartesian_rpy(ChainRole.VEHICLE)


def serial_from_screws(screws: np.ndarray, end_pose: np.ndarray, link_poses: np.ndarray | None = None,
                       names: Sequence[str] | None = None, kinds: Sequence[str] | None = None,
                       limits: Sequence[tuple[float, float]] | None = None,
                       role: ChainRole = ChainRole.ARM, description: str = "") -> SubChain:
    """Serial arm from its reference-configuration screws ``[ω; v]`` in the base frame.

    ``kinds`` defaults to revolute when |ω| = 1 and prismatic when ω = 0.  Intermediate link
    frames default to the end-effector orientation placed on the next joint's axis point.
    """
    screws = np.asarray(screws, dtype=float).reshape(-1, 6)
    n = len(screws)
    names = list(names) if names is not None else [f"q{k + 1}" for k in range(n)]
    lim = list(limits) if limits is not None else [(-np.inf, np.inf)] * n
    joints = []
    for k, s in enumerate(screws):
        kind = kinds[k] if kinds is not None else ("revolute" if np.linalg.norm(s[:3]) > 0.5 else "prismatic")
        if kind == "revolute":
            joints.append(Joint.revolute(names[k], s[:3], np.cross(s[:3], s[3:]) / max(np.dot(s[:3], s[:3]), 1e-300),
                                         *lim[k]))
        elif kind == "prismatic":
            joints.append(Joint.prismatic(names[k], s[3:], *lim[k]))
        else:
            raise ChainDefinitionError(f"unknown joint kind {kind!r}")
    end_pose = np.asarray(end_pose, dtype=float)
    if link_poses is None:
        points = [np.cross(s[:3], s[3:]) if np.linalg.norm(s[:3]) > 0.5 else end_pose[:3, 3] for s in screws[1:]]
        link_poses = np.array([homogeneous(end_pose[:3, :3], p) for p in points] + [end_pose])
    return SubChain(tuple(joints), np.asarray(link_poses, dtype=float), role, None,
                    description or f"{n}-joint serial arm")


def dh_transform(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Standard Denavit–Hartenberg link transform ``Rz(θ) Tz(d) Tx(a) Rx(α)``."""
    return homogeneous(rot_z(theta)) @ translation(0, 0, d) @ translation(a) @ homogeneous(rot_x(alpha))


def serial_from_dh(rows: Sequence[tuple[float, float, float, float]], kinds: str | None = None,
                   tool: np.ndarray | None = None, limits: Sequence[tuple[float, float]] | None = None,
                   role: ChainRole = ChainRole.ARM, description: str = "") -> SubChain:
    """Serial arm from standard DH rows ``(a, α, d, θ_offset)`` (m, rad).

    Joint k moves along/about the z axis of DH frame k−1: θ_k = q_k + θ_offset (``'R'``) or
    d_k = q_k + d (``'P'``).  The reference configuration q = 0 gives the link poses, and the
    screws are read there (steps 2–3 of §A.2.1).
    """
    kinds = kinds or "R" * len(rows)
    lim = list(limits) if limits is not None else [(-np.inf, np.inf)] * len(rows)
    frame = np.eye(4)
    joints, links = [], []
    for k, ((a, alpha, d, theta), kind) in enumerate(zip(rows, kinds)):
        z, o = frame[:3, 2], frame[:3, 3]
        name = f"q{k + 1}"
        joints.append(Joint.revolute(name, z, o, *lim[k]) if kind.upper() == "R" else Joint.prismatic(name, z, *lim[k]))
        frame = frame @ dh_transform(a, alpha, d, theta)
        links.append(frame.copy())
    if tool is not None:
        links[-1] = links[-1] @ np.asarray(tool, dtype=float)
    return SubChain(tuple(joints), np.array(links), role, None, description or f"DH arm ({kinds})")
