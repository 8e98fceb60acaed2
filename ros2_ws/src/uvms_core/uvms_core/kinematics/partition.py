"""Primary/secondary partition of the scene variables (thesis Eqs. 3.32, A.18; §1.7 of the digest).

``N q̇ = N_p q̇_p + N_s q̇_s = 0``.  Primary variables are imposed (task generators, locked
joints, stationary vehicle); secondary variables are solved for.  The partition is given by
variable or chain names (like Kast's ``partitioning`` vector, 1 = primary).  At construction
the structural block decomposition of N_s is pre-computed from B: secondary columns and
circuits that share no non-zero entry decouple, so N_s is block diagonal up to a
permutation (e.g. one block per arm when the vehicles are stationary, Eq. 4.12).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import networkx as nx
import numpy as np

from .errors import PartitionError
from .scene import Scene


@dataclass(frozen=True)
class BlockGroup:
    """Blocks of N_s with the same shape, solved together by batched LAPACK calls.

    ``rows`` (k, m) are rows of N and ``cols`` (k, n) positions inside the secondary vector.
    """

    rows: np.ndarray
    cols: np.ndarray

    @property
    def square(self) -> bool:
        """True when these blocks have as many unknowns as equations (exact inverse, Eq. 3.33)."""
        return self.rows.shape[1] == self.cols.shape[1]


class Partition:
    """Primary mask and index layout for one scene graph version."""

    def __init__(self, scene: Scene, primary: Iterable[str]) -> None:
        primary = list(primary)
        p_idx = np.unique(scene.indices(primary))
        mask = np.zeros(scene.dof, dtype=bool)
        mask[p_idx] = True
        self.primary_names = tuple(primary)
        self.graph_version = scene.graph_version
        self.primary_mask = mask
        self.primary = np.flatnonzero(mask)
        self.secondary = np.flatnonzero(~mask)
        self.variables = scene.variables
        lam = scene.order
        b = scene.circuit_matrix
        self.rows = lam * b.shape[0]
        if len(self.secondary) < self.rows:
            raise PartitionError(f"{len(self.secondary)} secondary variables but λl = {self.rows} constraints: "
                                 "N_s must have at least λl columns (§4.1.5)")
        self.groups, self.free = self._blocks(b, lam)

    @property
    def primary_variables(self) -> list[str]:
        """Primary variable names in column order."""
        return [self.variables[i] for i in self.primary]

    @property
    def secondary_variables(self) -> list[str]:
        """Secondary variable names in column order."""
        return [self.variables[i] for i in self.secondary]

    def _blocks(self, b: np.ndarray, lam: int) -> tuple[tuple[BlockGroup, ...], np.ndarray]:
        g = nx.Graph()
        g.add_nodes_from(("c", i) for i in range(b.shape[0]))
        for pos, col in enumerate(self.secondary):
            g.add_node(("s", pos))
            for i in np.flatnonzero(b[:, col]):
                g.add_edge(("c", int(i)), ("s", pos))
        shapes: dict[tuple[int, int], list[tuple[list[int], list[int]]]] = {}
        free: list[int] = []
        for comp in nx.connected_components(g):
            circ = sorted(i for kind, i in comp if kind == "c")
            cols = sorted(i for kind, i in comp if kind == "s")
            if not circ:
                free.extend(cols)  # secondary variables in no circuit: minimum-norm value 0
                continue
            rows = [lam * i + r for i in circ for r in range(lam)]
            shapes.setdefault((len(rows), len(cols)), []).append((rows, cols))
        groups = tuple(BlockGroup(np.array([r for r, _ in blocks], dtype=int).reshape(len(blocks), m),
                                  np.array([c for _, c in blocks], dtype=int).reshape(len(blocks), n))
                       for (m, n), blocks in sorted(shapes.items()))
        return groups, np.array(sorted(free), dtype=int)

    @property
    def block_shapes(self) -> list[tuple[int, int, int]]:
        """(count, rows, cols) of each block group of N_s."""
        return [(g.rows.shape[0], g.rows.shape[1], g.cols.shape[1]) for g in self.groups]
