"""Graph-dependent layout of a :class:`~uvms_core.kinematics.scene.Scene` (Algorithm 1, rebuilt
only when the graph changes).

Columns: every sub-chain's joints in insertion order, variables ``"<chain>.<joint>"``; the
motion graph and its circuit matrix B; and one product-of-exponentials tree (A.10).  The
reference-configuration screws of every joint are moved into the scene frame r,
``ξ_j = Ad(G_c(0)) ξ_j^local`` (A.12), with G_c(0) the base link's reference pose times the
chain's mount (Eqs. 4.17–4.18).  Then, with ``P_j`` the product of the finite screw
displacements of the joints between the root and joint j (A.6–A.8),

    ^r$̂_j(q) = Ad(P_parent(j)) ξ_j          (equal to 4.16–4.17 for any q).

This tree is handed to Pinocchio once (unaligned revolute/prismatic joints), so that one
``computeJointJacobians`` call per tick evaluates every P_j and every screw in C++.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin

from .errors import ChainDefinitionError
from .joints import JointKind
from .motion_graph import ChainEdges, MotionGraph
from .network import NetworkLayout
from .screws import ScrewSystem, transform_screws
from .subchains import ChainRole, SubChain

ROOT = "world"
CircuitSpec = str | Sequence[Sequence[tuple[str, int]]]


@dataclass(frozen=True)
class VariableInfo:
    """One scene variable (one motion-graph edge / one column of N)."""

    name: str
    chain: str
    joint: str
    index: int
    kind: JointKind
    role: ChainRole
    lower: float
    upper: float


@dataclass(frozen=True)
class Connection:
    """How a sub-chain was connected: link specs as given to :meth:`Scene.add_chain`."""

    name: str
    chain: SubChain
    base: str
    end: str | None
    mount: np.ndarray


@dataclass(frozen=True)
class _Entry:
    name: str
    chain: SubChain
    base: str
    end: str | None
    mount: np.ndarray
    connection: Connection


class _Layout:
    """Everything that only changes with the graph (Algorithm 1, ``updateLevel == TOTAL``)."""

    def __init__(self, entries: Sequence[_Entry], system: ScrewSystem, circuits: CircuitSpec) -> None:
        self.slices: dict[str, slice] = {}
        self.infos: list[VariableInfo] = []
        edges: list[ChainEdges] = []
        col = 0
        for e in entries:
            n = e.chain.dof
            self.slices[e.name] = slice(col, col + n)
            for k, j in enumerate(e.chain.joints):
                self.infos.append(VariableInfo(f"{e.name}.{j.name}", e.name, j.name, col + k, j.kind, e.chain.role,
                                               j.lower, j.upper))
            verts = [e.base] + [f"{e.name}/{k + 1}" for k in range(n)]
            if e.end is not None:
                verts[-1] = e.end
            edges.append(ChainEdges(e.name, tuple(range(col, col + n)), tuple(verts), e.end is not None))
            col += n
        self.n = col
        self.names = [v.name for v in self.infos]
        self.index = {name: i for i, name in enumerate(self.names)}
        self.revolute = np.array([v.kind is JointKind.REVOLUTE for v in self.infos], dtype=bool)
        self.graph = MotionGraph(ROOT, edges)
        if isinstance(circuits, str):
            if circuits == "fundamental":
                b = self.graph.fundamental_circuits()
            elif circuits == "cycle_basis":
                b = self.graph.cycle_basis_circuits()
            else:
                raise ChainDefinitionError(f"unknown circuit mode {circuits!r}")
        else:
            b = self.graph.explicit_circuits(circuits)
        self.closing = [e.name for e in entries if e.end is not None]
        # flattened product-of-exponentials tree, in column indices first
        root = self.n
        vertex: dict[str, tuple[int, np.ndarray]] = {ROOT: (root, np.eye(4))}
        base: dict[str, tuple[int, np.ndarray]] = {}
        end_home: dict[str, tuple[int, np.ndarray]] = {}
        parent = np.empty(self.n, dtype=int)
        xi = np.empty((self.n, 6))
        for e in entries:
            p0, h0 = vertex[e.base]
            g0 = h0 @ e.mount
            sl = self.slices[e.name]
            base[e.name] = (p0, g0)
            xi[sl] = transform_screws(g0, e.chain.screws)
            parent[sl] = [p0] + list(range(sl.start, sl.stop - 1))
            homes = g0[None] @ e.chain.link_poses
            for k in range(e.chain.dof):
                if e.end is None or k < e.chain.dof - 1:
                    vertex[f"{e.name}/{k + 1}"] = (sl.start + k, homes[k])
            end_home[e.name] = (sl.stop - 1, homes[-1])
        self.vertex = vertex
        self.base = base
        self.end_home = end_home
        self.network = NetworkLayout(b, system)
        self._build_tree(parent, xi)

    def _build_tree(self, parent: np.ndarray, xi: np.ndarray) -> None:
        """Pinocchio model of the flattened product-of-exponentials tree (one joint per column).

        Joint j's frame in the reference configuration is F_j = Trans(c_j), world-aligned, with
        c_j the axis point s_o = ω × v of a revolute joint (the parent's point for a prismatic
        one); its axis is ω_j (or the direction d_j).  Then Pinocchio's world Jacobian column j
        is ``Ad(P_parent(j)) ξ_j`` in ``[v; ω]`` order and ``oMi_j = P_j F_j``, where P_j is the
        product of the screw displacements from the root to joint j (A.10).
        """
        model = pin.Model()
        centre = np.zeros((self.n + 1, 3))  # slot n is the root
        for j in range(self.n):
            w, v = xi[j, :3], xi[j, 3:]
            p = parent[j]
            revolute = np.linalg.norm(w) > 0.5
            centre[j] = np.cross(w, v) if revolute else centre[p]
            joint = pin.JointModelRevoluteUnaligned(w) if revolute else pin.JointModelPrismaticUnaligned(v)
            model.addJoint(0 if p == self.n else int(p) + 1, joint,
                           pin.SE3(np.eye(3), centre[j] - centre[p]), f"j{j}")
        self.model = model
        self.data = model.createData()
        self.frame_inv = np.tile(np.eye(4), (self.n + 1, 1, 1))
        self.frame_inv[:, :3, 3] = -centre

    def pin_index(self, joint: int) -> int:
        """Pinocchio joint id of column ``joint`` (the root slot n maps to the universe, 0)."""
        return 0 if joint == self.n else joint + 1
