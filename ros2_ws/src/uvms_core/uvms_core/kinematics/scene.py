"""Scene chains built by composition of sub-chains (thesis §4.2, Eqs. 4.16–4.18; Algorithm 1).

A :class:`Scene` is the composite kinematic chain of a whole intervention scene: vehicles,
arms and virtual chains connected base-to-end.  Variables are namespaced automatically as
``"<chain>.<joint>"`` (step 4 of §4.2) and ordered by insertion, which fixes the columns of
D, B and N.

Composition (Eqs. 4.16–4.18).  Each sub-chain's screws are defined in its own base frame;
the scene frame r is the root link ("world", the inertial frame).  The base transform of
chain c_i is the predecessor's forward kinematics times a constant mounting offset (4.18),
so ``^r$̂_{ci} = ^rT_{ci} · ^{ci}D_{ci}`` (4.16) with ^rT_{ci} the product of Eq. 4.17.
This is Algorithm 1: the circuit matrix, the index layouts and the product-of-exponentials
tree (:mod:`.layout`) are rebuilt only when the graph changes
(``add_chain``/``remove_chain``/``set_circuits``); a tick only refreshes the screws (one
Pinocchio pass) and scatters them into N.
"""
from __future__ import annotations

from typing import Iterable, Mapping, Sequence

import numpy as np
import pinocchio as pin

from .errors import (
    ChainDefinitionError,
    DisconnectedGraphError,
    DuplicateNameError,
    FeedbackUnavailableError,
    UnknownVariableError,
    VirtualChainError,
    require_finite,
)
from .layout import ROOT, CircuitSpec, Connection, VariableInfo, _Entry, _Layout
from .motion_graph import MotionGraph
from .screws import ScrewSystem, inverse_transform, pose_error, screw_system, wrap_angle
from .subchains import SubChain

__all__ = ["ROOT", "CircuitSpec", "Connection", "Scene", "VariableInfo"]


class Scene:
    """Composite chain of sub-chains, its motion graph, screws, network matrix and position kinematics."""

    def __init__(self, system: str | ScrewSystem = "planar", circuits: CircuitSpec = "fundamental") -> None:
        self.system = screw_system(system)
        self._entries: dict[str, _Entry] = {}
        self._circuits: CircuitSpec = circuits
        self._layout: _Layout | None = None
        self._q = np.zeros(0)
        self._stored: dict[str, float] = {}
        self._screws_valid = False
        self.graph_version = 0

    # ------------------------------------------------------------------ composition / reconfiguration
    def add_chain(self, name: str, chain: SubChain, base: str = ROOT, end: str | None = None,
                  mount: np.ndarray | None = None, positions: Sequence[float] | None = None) -> None:
        """Connect ``chain`` with its base at link ``base`` (optionally offset by ``mount``, Eq. 4.18).

        ``base``/``end`` name links: ``"world"``, ``"<chain>"`` (its end-effector) or
        ``"<chain>:<k>"`` (its link k, 0 = its base link).  Giving ``end`` makes the chain close a
        circuit on that link.  Virtual chains must have exactly λ joints with independent screws
        (§A.3.2), otherwise :class:`VirtualChainError`.
        """
        if not name or "." in name or "/" in name or ":" in name or name == ROOT:
            raise ChainDefinitionError(f"invalid chain name {name!r}")
        if name in self._entries:
            raise DuplicateNameError(f"a sub-chain named {name!r} already exists")
        mount = np.eye(4) if mount is None else require_finite(f"mount of {name!r}", mount).reshape(4, 4)
        if self.system.order == 3 and not (chain.is_planar() and np.allclose(mount[2], [0, 0, 1, 0])
                                           and np.allclose(mount[:2, 2], 0.0)):
            raise ChainDefinitionError(f"sub-chain {name!r} is not planar but the scene screw system is planar")
        if chain.role.virtual:
            self._check_virtual(name, chain)
        entry = _Entry(name, chain, self._vertex(base), None if end is None else self._vertex(end), mount,
                       Connection(name, chain, base, end, mount))
        self._stash_positions()
        if positions is not None:
            values = require_finite(f"positions of {name!r}", positions).reshape(chain.dof)
            self._stored.update({f"{name}.{j}": float(v) for j, v in zip(chain.names, values)})
        self._entries[name] = entry
        self._graph_changed()

    def remove_chain(self, name: str) -> None:
        """Remove a sub-chain (reconfiguration, §4.3); refuses if other chains are connected to it."""
        if name not in self._entries:
            raise UnknownVariableError(name, self._entries)
        users = [e.name for e in self._entries.values() if e.name != name and any(
            v is not None and (v.startswith(f"{name}/")) for v in (e.base, e.end))]
        if users:
            raise DisconnectedGraphError(f"cannot remove {name!r}: sub-chains {users} are connected to it")
        self._stash_positions()
        del self._entries[name]
        self._stored = {k: v for k, v in self._stored.items() if not k.startswith(f"{name}.")}
        if not isinstance(self._circuits, str):
            self._circuits = "fundamental"
        self._graph_changed()

    def set_circuits(self, circuits: CircuitSpec) -> None:
        """Choose the independent circuits: ``"fundamental"`` (default, thesis orientation),
        ``"cycle_basis"`` (NetworkX) or explicit ``[[(chain, ±1), ...], ...]`` as in App. C."""
        self._stash_positions()
        previous, self._circuits = self._circuits, circuits
        self._graph_changed()
        try:
            self.layout  # validate now
        except Exception:
            self._circuits = previous
            self._graph_changed()
            raise

    def _check_virtual(self, name: str, chain: SubChain) -> None:
        lam = self.system.order
        if chain.dof != lam:
            raise VirtualChainError(f"virtual chain {name!r} has {chain.dof} joints but λ = {lam}: it would change "
                                    f"the mobility of the real chain by {chain.dof - lam:+d} (§A.3.2)")
        probe = np.random.default_rng(12345).uniform(0.3, 1.2, chain.dof)  # generic configuration
        rank = np.linalg.matrix_rank(chain.local_screws(probe)[:, self.system.rows], tol=1e-9)
        if rank < lam:
            raise VirtualChainError(f"virtual chain {name!r} has linearly dependent screws (rank {rank} < λ = {lam})")

    def _vertex(self, spec: str) -> str:
        if spec == ROOT:
            return ROOT
        name, _, k = spec.partition(":")
        if name not in self._entries:
            raise UnknownVariableError(name, self._entries)
        e = self._entries[name]
        n = e.chain.dof
        idx = n if not k else int(k)
        if not 0 <= idx <= n:
            raise ChainDefinitionError(f"link index {idx} out of range 0..{n} for chain {name!r}")
        if idx == 0:
            return e.base
        if idx == n and e.end is not None:
            return e.end
        return f"{name}/{idx}"

    def _stash_positions(self) -> None:
        if self._layout is not None:
            self._stored.update(zip(self._layout.names, self._q.tolist()))

    def _graph_changed(self) -> None:
        self._layout = None
        self.graph_version += 1
        self._screws_valid = False

    @property
    def layout(self) -> _Layout:
        """The graph-dependent layout, rebuilt lazily after a graph change (Algorithm 1)."""
        if self._layout is None:
            if not self._entries:
                raise DisconnectedGraphError("the scene has no sub-chains")
            self._stash_positions()
            lay = _Layout(list(self._entries.values()), self.system, self._circuits)
            self._q = np.array([self._stored.get(nm, 0.0) for nm in lay.names])
            self._layout = lay
        return self._layout

    # ------------------------------------------------------------------ variables
    @property
    def chain_names(self) -> list[str]:
        """Sub-chain names in column order."""
        return list(self._entries)

    @property
    def connections(self) -> list[Connection]:
        """The sub-chains and their connections, in column order (enough to rebuild the scene)."""
        return [e.connection for e in self._entries.values()]

    def chain(self, name: str) -> SubChain:
        """The sub-chain template registered as ``name``."""
        if name not in self._entries:
            raise UnknownVariableError(name, self._entries)
        return self._entries[name].chain

    @property
    def variables(self) -> list[str]:
        """Ordered variable names (column order of D, B, N and q̇)."""
        return list(self.layout.names)

    @property
    def variable_info(self) -> list[VariableInfo]:
        """Per-variable metadata: owning chain, joint, kind, role, limits."""
        return list(self.layout.infos)

    def chain_slice(self, name: str) -> slice:
        """Column range of a sub-chain."""
        if name not in self.layout.slices:
            raise UnknownVariableError(name, self.layout.slices)
        return self.layout.slices[name]

    def indices(self, names: Iterable[str]) -> np.ndarray:
        """Column indices of variables; a chain name stands for all of its variables."""
        lay = self.layout
        out: list[int] = []
        for nm in names:
            if nm in lay.index:
                out.append(lay.index[nm])
            elif nm in lay.slices:
                out.extend(range(lay.slices[nm].start, lay.slices[nm].stop))
            else:
                raise UnknownVariableError(nm, lay.names)
        return np.array(out, dtype=int)

    @property
    def revolute_mask(self) -> np.ndarray:
        """True for angle variables."""
        return self.layout.revolute.copy()

    # ------------------------------------------------------------------ network quantities
    @property
    def order(self) -> int:
        """λ, order of the screw system."""
        return self.system.order

    @property
    def dof(self) -> int:
        """F_b, gross degrees of freedom (number of motion-graph edges)."""
        return self.layout.n

    @property
    def circuit_matrix(self) -> np.ndarray:
        """B (l × F_b integers, Eq. A.13)."""
        return self.layout.network.circuit_matrix.copy()

    @property
    def n_circuits(self) -> int:
        """l, number of independent circuits."""
        return self.layout.network.circuit_matrix.shape[0]

    @property
    def circuit_mode(self) -> CircuitSpec:
        """``"fundamental"``, ``"cycle_basis"`` or the explicit circuit list in use."""
        return self._circuits

    @property
    def closing_chains(self) -> list[str]:
        """Chains that close circuits (row order of the fundamental circuits and closure errors)."""
        return list(self.layout.closing)

    @property
    def mobility(self) -> int:
        """F_N = F_b − λl (§A.3.1)."""
        return self.layout.network.mobility

    @property
    def motion_graph(self) -> MotionGraph:
        """The NetworkX motion graph (links → vertices, joints → directed edges)."""
        return self.layout.graph

    # ------------------------------------------------------------------ positions
    @property
    def positions(self) -> np.ndarray:
        """Copy of the current positions (rad / m) in column order."""
        self.layout  # (re)build after a graph change so that _q has the right size
        return self._q.copy()

    def set_positions(self, values: np.ndarray | Mapping[str, float]) -> None:
        """Set all positions (array in column order) or some of them (mapping variable name → value)."""
        lay = self.layout
        if isinstance(values, Mapping):
            unknown = [k for k in values if k not in lay.index]
            if unknown:
                raise UnknownVariableError(unknown[0], lay.names)
            idx = [lay.index[k] for k in values]
            self._q[idx] = require_finite("positions", np.array(list(values.values()), dtype=float))
        else:
            arr = require_finite("positions", values)
            if arr.shape != (lay.n,):
                raise ChainDefinitionError(f"expected {lay.n} positions, got shape {arr.shape}")
            self._q[:] = arr
        self._screws_valid = False

    def set_position_values(self, index: np.ndarray, values: np.ndarray) -> None:
        """Fast path: write ``values`` at column ``index`` (no name lookup)."""
        values = np.asarray(values, dtype=float)
        if not np.isfinite(values).all():
            require_finite("positions", values)
        self._q[index] = values
        self._screws_valid = False

    # ------------------------------------------------------------------ per-tick kinematics
    def _refresh(self) -> None:
        """Algorithm 1, per tick: one Pinocchio pass gives every joint screw and link pose."""
        if not self._screws_valid:
            lay = self.layout
            pin.computeJointJacobians(lay.model, lay.data, self._q)
            self._jacobian = lay.data.J
            self._screws_valid = True

    def screws(self) -> np.ndarray:
        """(F, 6) current normalised screws ``[ω; v]`` of all joints in the scene frame, column order."""
        self._refresh()
        return np.concatenate([self._jacobian[3:], self._jacobian[:3]]).T

    def screw_matrix(self) -> np.ndarray:
        """D (λ × F_b): the screws restricted to the screw-system rows (Eqs. 3.27, A.17)."""
        return self.screws()[:, self.system.rows].T

    def network_matrix(self) -> np.ndarray:
        """N (λl × F_b, Eq. A.17) at the current positions (internal buffer, overwritten next tick)."""
        self._refresh()
        return self.layout.network.assemble(self._jacobian)

    # ------------------------------------------------------------------ position kinematics
    def _product(self, joint: int) -> np.ndarray:
        """P_j, product of the screw displacements from the root through column ``joint`` (A.10)."""
        self._refresh()
        lay = self.layout
        return lay.data.oMi[lay.pin_index(joint)].homogeneous @ lay.frame_inv[joint]

    def link_pose(self, spec: str) -> np.ndarray:
        """Pose (4×4, scene frame) of a link: ``"world"``, ``"<chain>"`` (its end) or ``"<chain>:<k>"``."""
        vertex = self._vertex(spec)
        joint, home = self.layout.vertex[vertex]
        return self._product(joint) @ home

    def base_pose(self, name: str) -> np.ndarray:
        """Pose of a sub-chain's base frame (base link pose times mount, Eqs. 4.17–4.18)."""
        self.chain(name)
        joint, g0 = self.layout.base[name]
        return self._product(joint) @ g0

    def end_pose(self, name: str) -> np.ndarray:
        """End-effector pose of a sub-chain computed through its own joints (for a closing chain this
        may differ from the pose of the link it closes on: the difference is the closure error)."""
        self.chain(name)
        joint, home = self.layout.end_home[name]
        return self._product(joint) @ home

    def closure_errors(self) -> np.ndarray:
        """(l, λ) closure error of every circuit from position kinematics.

        Row i is ``[log(R_c R_tᵀ); p_c − p_t]`` restricted to the screw-system rows, where t is the
        pose of the closing link through the spanning tree and c its pose through closing chain i.
        """
        out = np.zeros((len(self.layout.closing), self.order))
        for i, name in enumerate(self.layout.closing):
            tree_pose = self.link_pose(name)
            out[i] = pose_error(tree_pose, self.end_pose(name))[list(self.system.rows)]
        return out

    def closure_coordinates(self, name: str) -> np.ndarray:
        """Coordinates of closing virtual chain ``name`` that close its circuit (monitoring, §A.3.2).

        These are the "actual" values q_a of Eq. 7.3: the virtual chain's inverse map applied to
        the pose of the closing link relative to the chain's base.  Angles are unwrapped to the
        branch nearest the current values.
        """
        chain = self.chain(name)
        if self._entries[name].end is None or chain.inverse is None:
            raise FeedbackUnavailableError(f"chain {name!r} is not a closing virtual chain with an inverse map")
        q = chain.inverse(inverse_transform(self.base_pose(name)) @ self.link_pose(name))
        sl = self.chain_slice(name)
        cur = self._q[sl]
        rev = self.layout.revolute[sl]
        return np.where(rev, cur + wrap_angle(q - cur), q)

    def close_virtual_chains(self, names: Sequence[str] | None = None) -> None:
        """Set closing virtual chains (all by default) to their closure coordinates."""
        for name in names if names is not None else self.layout.closing:
            self._q[self.chain_slice(name)] = self.closure_coordinates(name)
            self._screws_valid = False
