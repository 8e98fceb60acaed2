"""Run-time sub-chains (reconfiguration, thesis §4.3, Fig. 29), the same on the mission and guidance side.

A run-time chain is a virtual chain added to the scene while the mission runs
and removed later: the obstacle chain o between a point and the link that may
collide (Eqs. 4.13–4.15, 4.21), or a task/grasp chain (a UVMS joining a
cooperative transport, Eqs. 4.22–4.23). Adding one gives the scene new
screws D, a new circuit matrix B and so a new N. The mission decides the
change and publishes its description in the active chain; guidance applies
the identical change to its own scene with :func:`add_runtime_chain`, so
both keep the same columns in the same order. No rclpy here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from uvms_core.errors import UvmsError
from uvms_core.kinematics import Scene
from uvms_core.kinematics.scene import ROOT
from uvms_core.kinematics.subchains import (
    ChainRole,
    SubChain,
    planar_cartesian,
    planar_polar,
    spatial_cartesian_rpy,
    spatial_spherical,
)
from uvms_core.poses import PoseData, pose_from_matrix

WORLD = "world"
RUNTIME_CHAIN_ROLES = {"obstacle": ChainRole.OBSTACLE, "task": ChainRole.TASK, "grasp": ChainRole.GRASP}
"""Virtual chain kinds that may be added at run time."""


class ReconfigurationError(UvmsError, ValueError):
    """A run-time chain cannot be added or removed (the message says which and why)."""


@dataclass(frozen=True)
class RuntimeChain:
    """A virtual chain added at run time.

    ``base``/``end`` are link specs (``world``, ``<chain>``, ``<chain>:<k>``;
    ``end`` None for an open chain); ``mount`` the 4×4 base offset (m, rad)
    as 16 numbers, row-major; ``variables`` the scenario names of its joints
    in order.
    """

    name: str
    kind: str
    base: str
    end: str | None
    mount: tuple[float, ...]
    variables: tuple[str, ...]

    @classmethod
    def with_mount(cls, name: str, kind: str, base: str, end: str | None, mount: np.ndarray | None,
                   variables: Sequence[str]) -> "RuntimeChain":
        """A chain with a 4×4 mount array (identity when None)."""
        flat = np.eye(4) if mount is None else np.asarray(mount, dtype=float)
        if flat.shape != (4, 4) or not np.all(np.isfinite(flat)):
            raise ReconfigurationError(f"chain {name!r}: mount must be a finite 4×4 transform")
        return cls(name, kind, base, end, tuple(float(x) for x in flat.ravel()), tuple(variables))

    def mount_matrix(self) -> np.ndarray:
        """The mount as a 4×4 array."""
        return np.array(self.mount, dtype=float).reshape(4, 4)


def template(kind: str, order: int) -> SubChain:
    """The virtual chain of ``kind`` for a scene of order λ (3 planar, 6 spatial): obstacle chains are
    polar / spherical (their ρ is a distance), task and grasp chains Cartesian (§A.3.2)."""
    if kind not in RUNTIME_CHAIN_ROLES:
        raise ReconfigurationError(f"cannot add a {kind!r} chain at run time (kinds: {sorted(RUNTIME_CHAIN_ROLES)})")
    role = RUNTIME_CHAIN_ROLES[kind]
    if role is ChainRole.OBSTACLE:
        return planar_polar(role) if order == 3 else spatial_spherical(role)
    return planar_cartesian(role) if order == 3 else spatial_cartesian_rpy(role)


def _link(spec: str) -> str:
    return ROOT if spec == WORLD else spec


def add_runtime_chain(scene: Scene, scene_name: dict[str, str], chain: RuntimeChain) -> None:
    """Add ``chain`` to ``scene`` and its variables to ``scene_name`` (scenario → scene names).

    A closing chain starts at its closure coordinates (the values that close its
    circuit now).
    """
    sub = template(chain.kind, scene.order)
    if len(chain.variables) != sub.dof:
        raise ReconfigurationError(f"chain {chain.name!r} has {sub.dof} joints, {len(chain.variables)} names given")
    clash = [v for v in chain.variables if v in scene_name]
    if clash:
        raise ReconfigurationError(f"chain {chain.name!r}: variables {clash} already exist")
    end = None if chain.end is None else _link(chain.end)
    scene.add_chain(chain.name, sub, base=_link(chain.base), end=end, mount=chain.mount_matrix())
    if end is not None:
        scene.close_virtual_chains([chain.name])
    scene_name.update(zip(chain.variables, (f"{chain.name}.{joint}" for joint in sub.names)))


def remove_runtime_chain(scene: Scene, scene_name: dict[str, str], chain: str) -> None:
    """Remove a run-time chain from ``scene`` and its variables from ``scene_name``."""
    scene.remove_chain(chain)
    for variable in [v for v, s in scene_name.items() if s.startswith(f"{chain}.")]:
        del scene_name[variable]


def scenario_variables(scene: Scene, scene_name: dict[str, str]) -> list[str]:
    """Scenario variable names in the scene's column order (the columns of N)."""
    by_scene = {s: v for v, s in scene_name.items()}
    return [by_scene[name] for name in scene.variables]


def mount_poses(chains: Sequence[RuntimeChain]) -> list[PoseData]:
    """The chains' mounts as poses, one per chain (the active chain's ``added_chain_mounts``)."""
    return [pose_from_matrix(chain.mount_matrix()) for chain in chains]
