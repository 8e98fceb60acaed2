"""Integration of the secondary positions with closure control (thesis §A.4, §7.1.1, Eqs. 7.2–7.3, A.20–A.27).

Per step the primary variables follow a reference ``q_d(t), q̇_d(t)`` (positions are imposed,
§A.4) and the secondary ones are integrated from the Davies solution:

* explicit Euler (the thesis default, Δt = 0.01 s): ``q_s ← q_s + Δt q̇_s(t, q_s)``;
* classical RK4, re-solving Davies' equations at each stage with the reference at the stage time.

Drift of the closed chains is corrected either by

* CLIK (Eqs. 7.2–7.3): ``q̇_p = q̇_d + K_p e_d``, ``e_d = q_d − q_a``, with q_a of closing
  virtual chains measured from position kinematics of the real chain
  (:meth:`Scene.closure_coordinates`) and angular errors wrapped to (−π, π].  For a closed
  Cartesian pose chain (task, grasp: ``SubChain.pose_axes``) whose variables are all primary
  the same loop is closed on the pose itself, free of the roll-pitch-yaw singularity: with
  T_d the chain's end pose at q_d, T_a the pose of the link it closes on, R_b its base
  orientation and p_d the origin of T_d (all in the scene frame),

      e_ω = log(R_d R_aᵀ),   e_p = p_d − p_a,
      ω_c = R_b K_ω R_bᵀ e_ω,   v_c = R_b K_v R_bᵀ e_p − ω_c × p_d,

  and the correction twist ξ_c = [ω_c; v_c] enters each circuit i of the chain as the known
  term B_ic ξ_c (the place of N_p K_p e_d), so the closing link moves with the reference twist
  plus ξ_c and ė_ω = −K_ω e_ω, ė_p = −K_v e_p to first order at any orientation.  K_v, K_ω are
  the chain variables' gains on the base axes they translate along / rotate about (the roll,
  pitch and yaw gains act about base x, y, z; equal rotation gains, as every scenario gives,
  make the loop isotropic).  In the plane this is exactly the coordinate loop above (e_ω is
  the wrapped heading error); in space it replaces the RPY difference, which is undefined at
  pitch ±π/2.  The error reported for those variables is R_bᵀ e_p and R_bᵀ e_ω on the
  corresponding base axes (m, rad).  Otherwise by
* error virtual chains (A.20–A.26, :class:`ErrorChainClosure`): one PPR / 3P3R chain per
  circuit measures the closure error q_e and ``q̇_e = −K_e q_e`` is imposed, giving
  ``q̇_s = −N_s⁺(N_p q̇_p − N_e K_e q_e)`` (A.21) and ``K_e q_e + q̇_e = 0`` (A.22).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from .errors import CircuitError, FeedbackUnavailableError, PartitionError, require_finite
from .scene import Scene
from .screws import cross, inverse_transform, rotation_vector, transform_screws, wrap_angle
from .solver import DaviesSolver, SolveResult
from .subchains import ChainRole, planar_cartesian, spatial_cartesian_rpy

Reference = Callable[[float], tuple[np.ndarray, np.ndarray]]
"""t ↦ (q_d, q̇_d) of the primary variables, ordered like ``Partition.primary``."""


class ErrorChainClosure:
    """Error virtual chains of Simas (§A.4.2, A.20–A.25): one PPR (planar) or 3P3R (spatial) per circuit.

    For the fundamental circuit of closing chain c, the error chain runs from the end frame of c
    (pose through c) to the closing link (pose through the spanning tree):
    ``E = T_c⁻¹ T_link`` (A.24–A.25) and q_e are E's Cartesian/angle coordinates.  It lies on
    the virtual side of the circuit, so N_e = −[^r$̂_e] in that circuit's rows.
    """

    def __init__(self, scene: Scene, gains: float | np.ndarray) -> None:
        if not isinstance(scene.circuit_mode, str) or scene.circuit_mode != "fundamental":
            raise CircuitError("error chains need the fundamental circuits (one per closing chain)")
        self.scene = scene
        self.chain = planar_cartesian(ChainRole.ERROR) if scene.order == 3 else spatial_cartesian_rpy(ChainRole.ERROR)
        self.gains = np.broadcast_to(require_finite("error-chain gains", gains), (scene.order,)).copy()

    def errors(self) -> np.ndarray:
        """(l, λ) error-chain coordinates q_e (m, rad) of every circuit."""
        inverse = self.chain.inverse
        if inverse is None:
            raise CircuitError(f"error chain {self.chain.description!r} has no inverse map for its coordinates")
        return np.array([inverse(inverse_transform(self.scene.end_pose(c)) @ self.scene.link_pose(c))
                         for c in self.scene.closing_chains]).reshape(-1, self.scene.order)

    def bias(self) -> tuple[np.ndarray, np.ndarray]:
        """(q_e, N_e q̇_e) with q̇_e = −K_e q_e: the term added to N_p q̇_p in A.20–A.21."""
        lam = self.scene.order
        rows = list(self.scene.system.rows)
        q_e = self.errors()
        out = np.zeros(lam * len(q_e))
        for i, c in enumerate(self.scene.closing_chains):
            s_e = transform_screws(self.scene.end_pose(c), self.chain.local_screws(q_e[i]))[:, rows].T
            out[lam * i: lam * (i + 1)] = s_e @ (self.gains * q_e[i])  # (−S_e)(−K_e q_e)
        return q_e, out

    def settle(self, solver: DaviesSolver, dt: float = 1.0, tol: float = 1e-10, max_iter: int = 50) -> int:
        """Inner closure loop of A.27: primaries frozen (q̇_p = 0), ``q_s ← q_s + Δt q̇_s`` with
        q̇_s from A.21, until max |q_e| < ``tol``.  With K_e Δt = 1 each pass is a Newton step.

        Returns the number of passes; raises :class:`CircuitError` if it does not converge.
        """
        part = solver.partition
        zero = np.zeros(len(part.primary))
        for k in range(max_iter):
            q_e, bias = self.bias()
            if np.abs(q_e).max(initial=0.0) < tol:
                return k
            res = solver.solve(zero, bias)
            self.scene.set_position_values(part.secondary,
                                           self.scene.positions[part.secondary] + dt * res.qdot_secondary)
        raise CircuitError(f"error chains did not converge below {tol} in {max_iter} passes")


@dataclass(frozen=True)
class _PoseFeedback:
    """CLIK on the pose of one closed Cartesian chain (see the module docstring).

    ``translation`` / ``rotation``: (base axis, position in the primary vector) of the chain's
    translational / rotational variables; ``k_v`` / ``k_w`` the gains (1/s) on base x, y, z;
    ``circuits`` (i, B_ic) for every circuit the chain's columns belong to.
    """

    name: str
    translation: tuple[tuple[int, int], ...]
    rotation: tuple[tuple[int, int], ...]
    k_v: np.ndarray
    k_w: np.ndarray
    circuits: tuple[tuple[int, float], ...]


@dataclass(frozen=True)
class StepResult:
    """One integration step: the solve at the step start, the CLIK error there, and the new time."""

    t: float
    solve: SolveResult
    error: np.ndarray  # e_d = wrap(q_d − q_a) over the primary variables at the step start


class ClikIntegrator:
    """Euler or RK4 integration of the secondary positions with CLIK or error-chain closure."""

    _primary: np.ndarray  # primary columns the gains were mapped for, set by _prepare

    def __init__(self, solver: DaviesSolver, gains: Mapping[str, float] | None = None, method: str = "euler",
                 error_chains: ErrorChainClosure | None = None) -> None:
        if method not in ("euler", "rk4"):
            raise PartitionError(f"unknown integration method {method!r} (use 'euler' or 'rk4')")
        self.solver = solver
        self.scene = solver.scene
        self.method = method
        self.error_chains = error_chains
        self._gain_spec = dict(gains or {})
        self._version = -1

    def set_gains(self, gains: Mapping[str, float]) -> None:
        """Replace the CLIK gains (variable or chain names; 1/s), e.g. after a chain was added."""
        self._gain_spec = dict(gains)
        self._version = -1

    def _prepare(self) -> None:
        """Map gains onto the primary vector; find which gained variables are measured by closure,
        and which closed Cartesian chains are fed back on their pose."""
        part = self.solver.partition
        if self._version == self.scene.graph_version and self._primary is part.primary:
            return
        scene = self.scene
        k = np.zeros(scene.dof)
        for name, value in self._gain_spec.items():
            k[scene.indices([name])] = value
        if np.any(k[part.secondary] != 0):
            raise PartitionError("CLIK gains may only be set on primary variables")
        self._k = k[part.primary]
        self._k_joint = self._k.copy()  # the gains applied through the joint coordinates
        self._rev = scene.revolute_mask[part.primary]
        closing = set(scene.closing_chains)
        b = scene.circuit_matrix
        measured, poses = [], []
        for name in scene.chain_names:
            cols = np.arange(scene.dof)[scene.chain_slice(name)]
            gained = np.isin(part.primary, cols) & (self._k != 0)
            if not gained.any():
                continue
            chain = scene.chain(name)
            if name not in closing or chain.inverse is None:
                raise FeedbackUnavailableError(
                    f"CLIK gain on {name!r}: only variables of closing virtual chains can be measured (q_a, Eq. 7.3)")
            if chain.pose_axes is not None and part.primary_mask[cols].all():
                at = np.searchsorted(part.primary, cols)  # chain joint → position in the primary vector
                k_axes = [np.array([0.0 if j is None else self._k[at[j]] for j in axes]) for axes in chain.pose_axes]
                translation, rotation = (tuple((axis, int(at[j])) for axis, j in enumerate(axes) if j is not None)
                                         for axes in chain.pose_axes)
                circuits = tuple((int(i), float(b[i, cols[0]])) for i in np.flatnonzero(b[:, cols[0]]))
                poses.append(_PoseFeedback(name, translation, rotation, k_axes[0], k_axes[1], circuits))
                self._k_joint[at] = 0.0
                continue
            measured.append((name, np.flatnonzero(gained), np.searchsorted(cols, part.primary[gained])))
        self._measured = measured
        self._poses = poses
        self._primary = part.primary
        self._version = scene.graph_version

    def _pose_feedback(self, error: np.ndarray) -> np.ndarray:
        """The known term Σ B_ic ξ_c (λl) of the pose-fed chains; writes their errors into ``error``."""
        scene = self.scene
        lam = scene.order
        rows = list(scene.system.rows)
        bias = np.zeros(lam * scene.n_circuits)
        for fb in self._poses:
            desired, actual = scene.end_pose(fb.name), scene.link_pose(fb.name)
            r_b = scene.base_pose(fb.name)[:3, :3]
            e_w = r_b.T @ rotation_vector(desired[:3, :3] @ actual[:3, :3].T)  # base frame, rad
            e_p = r_b.T @ (desired[:3, 3] - actual[:3, 3])                      # base frame, m
            w_c = r_b @ (fb.k_w * e_w)
            xi = np.concatenate([w_c, r_b @ (fb.k_v * e_p) - cross(w_c, desired[:3, 3])])[rows]
            for i, sign in fb.circuits:
                bias[lam * i: lam * (i + 1)] += sign * xi
            for axis, pos in fb.translation:
                error[pos] = e_p[axis]
            for axis, pos in fb.rotation:
                error[pos] = e_w[axis]
        return bias

    @property
    def gains(self) -> np.ndarray:
        """K_p of Eq. 7.2 over the primary variables (ordered like ``Partition.primary``)."""
        self._prepare()
        return self._k.copy()

    def actual(self) -> np.ndarray:
        """q_a over the primary variables (Eq. 7.3): closure coordinates for closing virtual chains
        with gains (monitoring; at pitch ±π/2 their roll-pitch-yaw split is the φ = 0 one)."""
        self._prepare()
        qa = self._actual_joint()
        for fb in self._poses:
            sl = self.scene.chain_slice(fb.name)
            qa[np.searchsorted(self._primary, np.arange(sl.start, sl.stop))] = self.scene.closure_coordinates(fb.name)
        return qa

    def _actual_joint(self) -> np.ndarray:
        """q_a with closure coordinates only for the chains fed back through their joint coordinates."""
        qa = self.scene.positions[self._primary]
        for name, pos, local in self._measured:
            qa[pos] = self.scene.closure_coordinates(name)[local]
        return qa

    def rate(self, t: float, q_secondary: np.ndarray,
             reference: Reference) -> tuple[np.ndarray, SolveResult, np.ndarray]:
        """q̇_s at time t for secondary positions ``q_secondary`` (primaries set to q_d(t))."""
        self._prepare()
        part = self.solver.partition
        qd, qd_dot = reference(t)
        qd = require_finite("reference positions", qd)
        self.scene.set_position_values(part.secondary, q_secondary)
        self.scene.set_position_values(part.primary, qd)
        qa = self._actual_joint()  # measured with the primaries at the reference (e.g. the piece pose)
        error = np.where(self._rev, wrap_angle(qd - qa), qd - qa)
        qdot_p = require_finite("reference velocities", qd_dot) + self._k_joint * error
        bias = self._pose_feedback(error) if self._poses else None
        if self.error_chains is not None:
            chains_bias = self.error_chains.bias()[1]
            bias = chains_bias if bias is None else bias + chains_bias
        res = self.solver.solve(qdot_p, bias)
        return res.qdot_secondary, res, error

    def step(self, t: float, dt: float, reference: Reference) -> StepResult:
        """Advance the scene from t to t + dt; primaries end at q_d(t + dt)."""
        part = self.solver.partition
        qs = self.scene.positions[part.secondary]
        k1, res, err = self.rate(t, qs, reference)
        if self.method == "euler":
            qs_new = qs + dt * k1
        else:
            k2 = self.rate(t + dt / 2, qs + dt / 2 * k1, reference)[0]
            k3 = self.rate(t + dt / 2, qs + dt / 2 * k2, reference)[0]
            k4 = self.rate(t + dt, qs + dt * k3, reference)[0]
            qs_new = qs + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.scene.set_position_values(part.secondary, qs_new)
        self.scene.set_position_values(part.primary, reference(t + dt)[0])
        return StepResult(t + dt, res, err)
