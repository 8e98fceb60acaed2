"""Screw matrix D and network matrix N (thesis Eqs. 3.26–3.31, A.16–A.17).

``N = [D·diag(B_1); …; D·diag(B_l)]`` (λl × F_b) and Davies' closure law ``N q̇ = 0``.
:class:`NetworkLayout` turns B into flat index arrays once per graph change, so that each
tick assembles N with a single vectorised gather/scatter from the (F, 6) screw array.
"""
from __future__ import annotations

import numpy as np

from .screws import ScrewSystem


def mobility(n_edges: int, order: int, n_circuits: int) -> int:
    """F_N = F_b − λ·l (§A.3.1)."""
    return n_edges - order * n_circuits


def network_matrix_dense(d: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Literal Eq. A.17 from D (λ × F) and B (l × F): stacks D·diag(B_i) (reference implementation)."""
    return np.vstack([d @ np.diag(row) for row in b]) if len(b) else np.zeros((0, d.shape[1]))


class NetworkLayout:
    """Pre-computed scatter pattern of N for a fixed circuit matrix B and screw system."""

    def __init__(self, b: np.ndarray, system: ScrewSystem) -> None:
        self.circuit_matrix = np.asarray(b, dtype=int)
        self.system = system
        lam = system.order
        n_circ, n_edges = self.circuit_matrix.shape
        self.shape = (lam * n_circ, n_edges)
        circ, col = np.nonzero(self.circuit_matrix)
        rows = np.asarray(system.rows)
        self._target = ((lam * circ[:, None] + np.arange(lam)[None, :]) * n_edges + col[:, None]).ravel()
        # source: Pinocchio world Jacobian (6 × F, rows [v; ω]); screw row r ↔ Jacobian row (r + 3) % 6
        self._src_row = np.tile((rows + 3) % 6, len(col))
        self._src_col = np.repeat(col, lam)
        self._sign = np.repeat(self.circuit_matrix[circ, col].astype(float), lam)
        self._n = np.zeros(self.shape)
        self._n_flat = self._n.reshape(-1)

    @property
    def mobility(self) -> int:
        """F_N of the network."""
        return mobility(self.shape[1], self.system.order, self.circuit_matrix.shape[0])

    def assemble(self, jacobian: np.ndarray) -> np.ndarray:
        """Fill N from the 6 × F world Jacobian ``[v; ω]`` whose columns are the current joint screws.

        Returns the internal array (overwritten by the next call).
        """
        self._n_flat[self._target] = jacobian[self._src_row, self._src_col] * self._sign
        return self._n
