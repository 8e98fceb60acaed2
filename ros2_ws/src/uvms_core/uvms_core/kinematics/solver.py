"""Davies' method: solve the secondary velocities of a partitioned network (Eqs. 3.33, 3.34, 6.1).

``N_s q̇_s = −N_p q̇_p`` (A.19) is solved block by block (see :class:`~.partition.Partition`):

* square, well-conditioned block: exact inverse, ``q̇_s = −N_s⁻¹ N_p q̇_p`` (3.33), LU solve;
* redundant block: weighted pseudo-inverse (6.1) ``N_s† = W⁻¹N_sᵀ(N_s W⁻¹ N_sᵀ)⁻¹`` with
  W = diag(w) from per-variable weights, minimising ½ q̇_sᵀ W q̇_s (W = I is Moore–Penrose, 3.34);
  a large weight gives small motion of that variable (§7.1.1);
* near-singular block (smallest singular value σ_min of N_s W^{-1/2} below ``threshold``):
  damped least squares ``W⁻¹N_sᵀ(N_s W⁻¹ N_sᵀ + μ²I)⁻¹`` with the variable damping
  μ² = (1 − (σ_min/ε)²) μ_max².

Weights act on redundant blocks only: a square block has one solution whatever W, so its
conditioning, rank and damping are those of N_s itself (a weight far from 1 on a square block,
e.g. during a smooth weight blend after a switch, must not look like a singularity).  Every
solve reports the 2-norm condition number and the rank of N_s W^{-1/2} (from the
eigenvalues σ² of the Gram matrix), the residual ‖N q̇‖ and the damping used.  An optional
null-space objective adds ``W^{-1/2}(I − N_w⁺N_w)W^{-1/2} z`` with z = −k ∇H, which does not
disturb the constraints (method of kinematic constraints, soft version, §A.4.1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping, Protocol

import numpy as np

from .errors import PartitionError, SingularPartitionError, require_finite
from .partition import Partition
from .scene import Scene

_eigvalsh: Callable[..., np.ndarray]  # eigenvalues of stacked symmetric matrices, ascending
_solve: Callable[..., np.ndarray]     # x of a x = b for stacked square a
try:  # the LAPACK gufuncs behind np.linalg, without the wrappers' ~6 µs overhead per call on tiny blocks
    from numpy.linalg import _umath_linalg

    _eigvalsh = _umath_linalg.eigvalsh_lo
    _solve = _umath_linalg.solve
except (ImportError, AttributeError):  # pragma: no cover - other numpy layouts
    _eigvalsh = np.linalg.eigvalsh
    _solve = np.linalg.solve


@dataclass(frozen=True)
class DampingPolicy:
    """Damped-least-squares settings; ``enabled=False`` makes singular N_s an error.

    ``threshold`` ε and ``max_damping`` μ_max set the variable damping; ``rank_tolerance`` is the
    singular-value ratio σ/σ_max below which a direction counts as lost (the Gram eigenvalues
    are accurate to ~1e-16 σ_max², so ratios below ~1e-8 are not resolvable).
    """

    enabled: bool = True
    threshold: float = 1e-3
    max_damping: float = 1e-2
    rank_tolerance: float = 1e-7


@dataclass(frozen=True)
class SolveResult:
    """Outcome of one Davies solve."""

    qdot: np.ndarray            # all variables, column order (primary as imposed, secondary solved)
    qdot_secondary: np.ndarray  # secondary variables, column order
    condition: float            # 2-norm condition number of N_s W^{-1/2}
    rank: int                   # numerical rank of N_s
    rows: int                   # λl, the rank needed for a feasible solve
    residual: float             # ‖N q̇ + bias‖ (Davies closure law 3.26)
    damping: float              # largest damping factor μ used (0 when undamped)
    method: str                 # "inverse", "pseudo-inverse", "weighted pseudo-inverse" or "damped"


class NullSpaceObjective(Protocol):
    """Secondary objective H(q) to be decreased in the null space of N_s."""

    def gradient(self, scene: Scene, secondary: np.ndarray) -> np.ndarray:
        """∇H with respect to the secondary variables (columns ``secondary``)."""


class JointLimitObjective:
    """H = Σ ((q − q_mid)/(q_max − q_min))² over variables with finite limits (joint-limit avoidance)."""

    def __init__(self, scene: Scene, gain: float = 1.0) -> None:
        info = scene.variable_info
        lo = np.array([v.lower for v in info])
        hi = np.array([v.upper for v in info])
        finite = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
        lo, hi = np.where(finite, lo, 0.0), np.where(finite, hi, 1.0)
        self._mid = (lo + hi) / 2.0
        self._scale = np.where(finite, 1.0 / (hi - lo) ** 2, 0.0)
        self.gain = gain

    def gradient(self, scene: Scene, secondary: np.ndarray) -> np.ndarray:
        """∇H = 2 gain (q − q_mid)/(q_max − q_min)² for the secondary variables (zero where limits are infinite)."""
        q = scene.positions[secondary]
        return self.gain * 2.0 * (q - self._mid[secondary]) * self._scale[secondary]


class DaviesSolver:
    """Partitioned Davies solver bound to a scene; re-derives its layout when the graph changes."""

    def __init__(self, scene: Scene, primary: Iterable[str], weights: Mapping[str, float] | None = None,
                 damping: DampingPolicy = DampingPolicy(), objective: NullSpaceObjective | None = None) -> None:
        self.scene = scene
        self.damping = damping
        self.objective = objective
        self._primary = list(primary)
        self._weights: dict[str, float] = {}
        self._partition: Partition | None = None
        if weights:
            self.set_weights(weights)

    # ------------------------------------------------------------------ configuration
    def repartition(self, primary: Iterable[str]) -> None:
        """Change the primary set (repartitioning, §4.3); validated immediately."""
        self._primary = list(primary)
        self._partition = None
        self.partition

    def set_weights(self, weights: Mapping[str, float]) -> None:
        """Per-variable weights of Eq. 6.1 (variable or chain names; default 1)."""
        self.scene.indices(weights.keys())  # raises UnknownVariableError for bad names
        w = require_finite("weights", np.array(list(weights.values()), dtype=float))
        if np.any(w <= 0):
            raise PartitionError("pseudo-inverse weights must be positive (W positive definite)")
        self._weights.update(dict(zip(weights.keys(), w.tolist())))
        self._partition = None

    @property
    def partition(self) -> Partition:
        """Current partition (rebuilt after a graph change: Algorithm 1)."""
        if self._partition is None or self._partition.graph_version != self.scene.graph_version:
            part = Partition(self.scene, self._primary)
            w = np.ones(self.scene.dof)
            for name, value in self._weights.items():
                w[self.scene.indices([name])] = value
            self._winv_sqrt = 1.0 / np.sqrt(w)
            self._weighted = bool(np.any(w[part.secondary] != 1.0))
            n_cols = self.scene.dof
            self._groups = [(g, part.secondary[g.cols], self._winv_sqrt[part.secondary[g.cols]],
                             (g.rows[:, :, None] * n_cols + part.secondary[g.cols][:, None, :]))
                            for g in part.groups]
            self._partition = part
        return self._partition

    @property
    def weights(self) -> np.ndarray:
        """Per-variable weights in column order."""
        self.partition
        return 1.0 / self._winv_sqrt ** 2

    # ------------------------------------------------------------------ solve
    def solve(self, qdot_primary: np.ndarray, bias: np.ndarray | None = None) -> SolveResult:
        """Solve ``N_s q̇_s = −N_p q̇_p − bias`` at the scene's current positions.

        ``qdot_primary`` is ordered like :attr:`Partition.primary`; ``bias`` (λl) is an extra
        known term such as N_e q̇_e of the error chains (A.20).
        """
        part = self.partition
        qp = np.asarray(qdot_primary, dtype=float)
        if not math.isfinite(qp.sum()):  # NaN/inf propagate through the sum (cheaper than isfinite().all())
            require_finite("primary velocities", qp)
        if qp.shape != part.primary.shape:
            raise PartitionError(f"expected {len(part.primary)} primary velocities, got shape {qp.shape}")
        n = self.scene.network_matrix()
        qdot = np.zeros(n.shape[1])
        qdot[part.primary] = qp
        rhs = -(n @ qdot)  # −N_p q̇_p (secondary entries are still zero)
        if bias is not None:
            rhs -= require_finite("bias", bias)
        pol = self.damping
        n_flat = n.reshape(-1)
        blocks = []
        ev_min, ev_max = np.inf, 0.0
        for g, cols, winv, flat in self._groups:
            nw = n_flat[flat]
            if self._weighted and not g.square:  # W cannot change a square block's exact solution
                nw *= winv[:, None, :]
            gram = nw @ nw.transpose(0, 2, 1)
            ev = _eigvalsh(gram)  # ascending per block
            lo, hi = (ev[0, 0], ev[0, -1]) if len(ev) == 1 else (ev[:, 0].min(), ev[:, -1].max())
            ev_min, ev_max = min(ev_min, lo), max(ev_max, hi)
            blocks.append((g, cols, winv, nw, gram, ev))
        tol = (pol.rank_tolerance * max(1.0, math.sqrt(ev_max))) ** 2
        rank = part.rows if ev_min > tol else sum(int(np.count_nonzero(b[5] > tol)) for b in blocks)
        cond = math.sqrt(ev_max / ev_min) if ev_min > tol else math.inf
        if rank < part.rows and not pol.enabled:
            raise SingularPartitionError(rank, part.rows, cond)
        damp = pol.enabled and ev_min < pol.threshold ** 2
        mu_used = 0.0
        all_square = True
        for g, cols, winv, nw, gram, ev in blocks:
            b = rhs[g.rows]
            mu2 = None
            if damp:
                sig_min = np.sqrt(np.clip(ev[:, 0], 0.0, None))
                mu2 = np.where(sig_min < pol.threshold,
                               (1.0 - (sig_min / pol.threshold) ** 2) * pol.max_damping ** 2, 0.0)
            if g.square and (mu2 is None or not mu2.any()):
                y = _solve(nw, b[..., None])[..., 0]
            else:
                all_square = all_square and g.square
                reg = gram if mu2 is None else gram + mu2[:, None, None] * np.eye(gram.shape[1])
                y = np.einsum("kmn,km->kn", nw, _solve(reg, b[..., None])[..., 0])
                if mu2 is not None:
                    mu_used = max(mu_used, float(np.sqrt(mu2.max())))
            qdot[cols] = winv * y if self._weighted and not g.square else y
        if self.objective is not None:
            self._null_space_step(self.objective, qdot, part, n)
        residual = n @ qdot
        if bias is not None:
            residual += bias
        residual_norm = math.sqrt(residual @ residual)
        if not math.isfinite(residual_norm):  # q̇ overflowed: numerically singular beyond damping
            raise SingularPartitionError(rank, part.rows, cond)
        method = "damped" if mu_used > 0 else ("inverse" if all_square else
                                               ("weighted pseudo-inverse" if self._weighted else "pseudo-inverse"))
        return SolveResult(qdot, qdot[part.secondary], cond, rank, part.rows, residual_norm, mu_used, method)

    def _null_space_step(self, objective: NullSpaceObjective, qdot: np.ndarray, part: Partition,
                         n: np.ndarray) -> None:
        """Add the projected step ``W^{-1/2}(I − N_w⁺N_w)W^{-1/2}(−∇H)`` of ``objective`` H to q̇_s."""
        z = np.zeros(n.shape[1])
        z[part.secondary] = -objective.gradient(self.scene, part.secondary)
        zw = z * self._winv_sqrt
        step = zw.copy()
        for g, cols, winv, _ in self._groups:
            if g.square:
                step[cols] = 0.0
                continue
            nw = n[g.rows[:, :, None], cols[:, None, :]] * winv[:, None, :]
            zb = zw[cols]
            # projector I − N_wᵀ(N_w N_wᵀ)⁺N_w, block by block
            step[cols] = zb - np.stack([a.T @ np.linalg.lstsq(a @ a.T, a @ v, rcond=None)[0] for a, v in zip(nw, zb)])
        qdot[part.secondary] += (step * self._winv_sqrt)[part.secondary]
