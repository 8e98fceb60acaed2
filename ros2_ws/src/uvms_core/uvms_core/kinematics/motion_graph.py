"""Motion graph and circuit matrix B (thesis §3.3, §A.2.2, Eqs. A.13–A.14).

Vertices are links, edges are 1-DOF joints directed from the link they move relative to
("from") to the link they move ("to").  Each closing sub-chain (one declared with an
``end``) closes one independent circuit; every other joint edge belongs to a spanning
arborescence rooted at the root link, which also fixes position kinematics.  The
*fundamental* circuit of a closing chain c from vertex b to vertex e is oriented like the
thesis (C.50, C.60, C.64, C.85): +1 on the tree path root→e, −1 on the tree path root→b
(common edges cancel) and −1 on the joints of c.  Alternatives: a NetworkX cycle basis, or
circuits given explicitly as signed lists of sub-chains, as the thesis did.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import networkx as nx
import numpy as np

from .errors import CircuitError, DisconnectedGraphError, UnknownVariableError


@dataclass(frozen=True)
class ChainEdges:
    """Edges contributed by one sub-chain: its joint columns and the vertices they join."""

    name: str
    columns: tuple[int, ...]
    vertices: tuple[str, ...]  # len(columns) + 1 vertices: base, link 1, ..., end
    closing: bool


class MotionGraph:
    """Directed motion graph of a scene, built with NetworkX."""

    def __init__(self, root: str, chains: Sequence[ChainEdges]) -> None:
        self.root = root
        self.chains = list(chains)
        self.n_edges = sum(len(c.columns) for c in chains)
        self.graph = nx.MultiDiGraph()
        self.graph.add_node(root)
        self.tree = nx.DiGraph()
        self.tree.add_node(root)
        self._edge_of: dict[tuple[str, str], int] = {}
        for c in self.chains:
            for k, col in enumerate(c.columns):
                u, v = c.vertices[k], c.vertices[k + 1]
                self.graph.add_edge(u, v, key=col, column=col, chain=c.name)
                if not (c.closing and k == len(c.columns) - 1):
                    self.tree.add_edge(u, v, column=col)
        if not nx.is_weakly_connected(self.graph):
            parts = [sorted(p) for p in nx.weakly_connected_components(self.graph) if self.root not in p]
            raise DisconnectedGraphError(f"motion graph is not connected to {self.root!r}: isolated {parts}")
        self.cyclomatic = self.n_edges - self.graph.number_of_nodes() + 1

    def tree_path_columns(self, vertex: str) -> list[int]:
        """Joint columns on the spanning-tree path from the root to ``vertex``."""
        path = nx.shortest_path(self.tree, self.root, vertex)
        return [self.tree.edges[u, v]["column"] for u, v in zip(path[:-1], path[1:])]

    def fundamental_circuits(self) -> np.ndarray:
        """Circuit matrix B (l × F_b, entries 0/±1), one row per closing chain (Eq. A.13)."""
        rows = []
        for c in self.chains:
            if not c.closing:
                continue
            row = np.zeros(self.n_edges, dtype=int)
            row[self.tree_path_columns(c.vertices[-1])] += 1
            row[self.tree_path_columns(c.vertices[0])] -= 1
            row[list(c.columns)] = -1
            rows.append(row)
        return np.array(rows, dtype=int).reshape(len(rows), self.n_edges)

    def cycle_basis_circuits(self) -> np.ndarray:
        """Circuit matrix from ``networkx.cycle_basis`` of the undirected motion graph.

        Each cycle is walked in NetworkX's vertex order; an edge traversed along its direction
        gets +1, against it −1.  Parallel joints between the same two links are not supported.
        """
        simple = nx.Graph()
        for u, v, data in self.graph.edges(data=True):
            if simple.has_edge(u, v):
                raise CircuitError(f"parallel joints between {u!r} and {v!r}: use fundamental circuits")
            simple.add_edge(u, v, column=data["column"], forward=(u, v))
        rows = []
        for cycle in nx.cycle_basis(simple, self.root):
            row = np.zeros(self.n_edges, dtype=int)
            for a, b in zip(cycle, cycle[1:] + cycle[:1]):
                data = simple.edges[a, b]
                row[data["column"]] = 1 if data["forward"] == (a, b) else -1
            rows.append(row)
        return np.array(rows, dtype=int).reshape(len(rows), self.n_edges)

    def explicit_circuits(self, circuits: Sequence[Sequence[tuple[str, int]]]) -> np.ndarray:
        """Circuit matrix from circuits given as ``[(chain name, ±1), ...]`` (thesis style, e.g. C.60).

        Raises :class:`CircuitError` if a circuit is not a closed cycle of the motion graph or
        the circuits are not independent or too few (l must equal the cyclomatic number).
        """
        by_name = {c.name: c for c in self.chains}
        rows = []
        for circuit in circuits:
            row = np.zeros(self.n_edges, dtype=int)
            for name, sign in circuit:
                if name not in by_name:
                    raise UnknownVariableError(name, by_name)
                if sign not in (1, -1):
                    raise CircuitError(f"circuit sign for {name!r} must be +1 or -1, got {sign}")
                row[list(by_name[name].columns)] = sign
            rows.append(row)
        b = np.array(rows, dtype=int).reshape(len(rows), self.n_edges)
        self.check_circuits(b)
        return b

    def check_circuits(self, b: np.ndarray) -> None:
        """Verify that each row of B is a closed cycle (zero net flow at every vertex) and rank(B) = l."""
        nodes = {n: i for i, n in enumerate(self.graph.nodes)}
        incidence = np.zeros((len(nodes), self.n_edges))
        for u, v, data in self.graph.edges(data=True):
            incidence[nodes[u], data["column"]] -= 1.0
            incidence[nodes[v], data["column"]] += 1.0
        flow = incidence @ b.T
        if np.any(np.abs(flow) > 0):
            bad = sorted(set(np.nonzero(np.abs(flow) > 0)[1].tolist()))
            raise CircuitError(f"circuits {bad} are not closed cycles of the motion graph")
        if len(b) != self.cyclomatic or (len(b) and np.linalg.matrix_rank(b) != len(b)):
            raise CircuitError(f"need {self.cyclomatic} independent circuits, got {len(b)} of rank "
                               f"{np.linalg.matrix_rank(b) if len(b) else 0}")
