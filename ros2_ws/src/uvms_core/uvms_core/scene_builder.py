"""Build the kinematic scene of a validated scenario (thesis §4.2, the six composition steps).

Steps 1–4 (graph, sub-chains, chain bank, renaming) are the scenario file and
its chain library; this module does steps 5–6: it creates each sub-chain of
:mod:`uvms_core.kinematics`, connects it base-to-end with its mount
(Eq. 4.18) and sets the initial configuration so that every circuit closes.

Variables keep the scenario's names (``q_v1``, ``q_m1_2``, ...) on every topic;
the scene names them ``<chain>.<joint>``. :class:`BuiltScene` maps between both.

Joint limits: a URDF arm's limits apply unless the scenario's ``limits`` override them, and
they are added to the resolved chain's ``limits`` (as if the file had given them).

Initial configuration: chains with ``initial`` are fixed there; chains with
``initial_guess`` are solved, with every virtual chain that has no ``initial``,
by Gauss–Newton on the circuit closure errors (minimum-norm steps, so free
variables move as little as possible from their start). A configuration that
does not close to ``CLOSURE_TOLERANCE`` is reported as unreachable, naming the
chains solved.
"""

from __future__ import annotations

import sysconfig
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from uvms_core.kinematics.errors import KinematicsError
from uvms_core.kinematics.scene import ROOT, Scene
from uvms_core.kinematics.screws import homogeneous, rot_x, rot_y, rot_z, wrap_angle
from uvms_core.kinematics.subchains import (
    ChainRole,
    SubChain,
    planar_cartesian,
    planar_polar,
    planar_serial,
    serial_from_dh,
    spatial_cartesian_rpy,
    spatial_spherical,
    vehicle_6dof,
    vehicle_planar,
)
from uvms_core.kinematics.urdf import serial_from_urdf
from uvms_core.scenario import (
    WORLD,
    DHSerialParams,
    Mount,
    PlanarSerialParams,
    ResolvedChain,
    Scenario,
    ScenarioError,
    UrdfParams,
    load_scenario,
    resolve_scenario_file,
)
from uvms_core.scenario.files import PACKAGE_PREFIX, FileLimitError, check_urdf, split_package_url

CLOSURE_TOLERANCE = 1e-10      # max |closure error| (m, rad) of the initial configuration
MAX_NEWTON_ITERATIONS = 100
FINITE_DIFFERENCE_STEP = 1e-7  # of the closure Jacobian (m, rad)


@dataclass
class BuiltScene:
    """A scenario's scene and the mapping between scenario and scene variable names."""

    scenario: Scenario
    scene: Scene
    scene_name: dict[str, str]      # scenario variable → scene variable ("<chain>.<joint>")

    @property
    def variables(self) -> list[str]:
        """Scenario variable names in the scene's column order (the columns of N)."""
        by_scene = {v: k for k, v in self.scene_name.items()}
        return [by_scene[name] for name in self.scene.variables]

    def scene_names(self, names: Iterable[str]) -> list[str]:
        """Scene names of scenario variables."""
        return [self.scene_name[name] for name in names]

    def positions(self) -> dict[str, float]:
        """Current positions by scenario variable name (m, rad)."""
        return dict(zip(self.variables, self.scene.positions.tolist()))


def mount_transform(mount: Mount) -> np.ndarray:
    """4×4 transform of a mount: translation (x, y, z), rotation Rz(yaw) Ry(pitch) Rx(roll) (Eq. 3.6)."""
    rotation = rot_z(mount.yaw) @ rot_y(mount.pitch) @ rot_x(mount.roll)
    return homogeneous(rotation, np.array([mount.x, mount.y, mount.z]))


def resolve_urdf_path(file: str, scenario_file: str) -> Path:
    """A URDF path, checked (:func:`~uvms_core.scenario.files.check_urdf`: a regular file within
    the URDF size and joint limits): ``package://<package>/<path>`` (ament index, then Python-wheel
    data; the path relative, without ``..``), or a path relative to the scenario file's folder."""
    path = _urdf_location(file, scenario_file)
    try:
        check_urdf(path)
    except FileLimitError as error:
        raise FileLimitError(f"URDF {path}: {error}") from None
    return path


def _urdf_location(file: str, scenario_file: str) -> Path:
    if file.startswith(PACKAGE_PREFIX):
        package, relative = split_package_url(file)
        roots = []
        try:
            roots.append(Path(get_package_share_directory(package)))
        except (PackageNotFoundError, OSError):  # not in the ament index, or no ROS environment at all
            pass
        # Python wheels built with cmeel (example-robot-data) keep their share folder here.
        roots.append(Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / package)
        for root in roots:
            if (root / relative).is_file():
                return root / relative
        raise FileNotFoundError(f"{file}: not found under {[str(r) for r in roots]}")
    path = Path(file)
    return path if path.is_absolute() else Path(scenario_file).resolve().parent / path


def _sub_chain(chain: ResolvedChain, planar: bool, scenario_file: str) -> SubChain:
    """The kinematics sub-chain of one scenario chain (its joints renamed later by the scene)."""
    limits = [(lower, upper) for lower, upper in (chain.limits.get(v, (-np.inf, np.inf)) for v in chain.spec.variables)]
    params = chain.params
    if chain.type == "vehicle_planar":
        return vehicle_planar()
    if chain.type == "vehicle_spatial":
        return vehicle_6dof()
    if chain.type == "task":
        return planar_cartesian(ChainRole.TASK) if planar else spatial_cartesian_rpy(ChainRole.TASK)
    if chain.type == "grasp":
        return planar_cartesian(ChainRole.GRASP) if planar else spatial_cartesian_rpy(ChainRole.GRASP)
    if chain.type == "obstacle":
        return planar_polar(ChainRole.OBSTACLE) if planar else spatial_spherical(ChainRole.OBSTACLE)
    if isinstance(params, PlanarSerialParams):
        return planar_serial(params.lengths, kinds=params.joints, limits=limits)
    if isinstance(params, DHSerialParams):
        rows = [(row.a, row.alpha, row.d, row.theta) for row in params.rows]
        return serial_from_dh(rows, kinds=params.joints, limits=limits)
    if isinstance(params, UrdfParams):
        path = resolve_urdf_path(params.file, scenario_file)
        arm = serial_from_urdf(path, params.tip_link, params.base_link)
        if len(limits) != arm.dof:
            return arm  # wrong variable count: build_scene reports it
        return arm.with_limits([chain.limits.get(v) for v in chain.spec.variables])  # the file's limits win
    raise AssertionError(f"chain type {chain.type} has no builder")  # the schema admits no other type


def _complete_limits(chain: ResolvedChain, sub_chain: SubChain) -> None:
    """Add the sub-chain's finite joint limits (a URDF's) to the chain's ``limits`` where the
    scenario gives none, so that guards (``limit_margin``) and reports see the limits in force."""
    for variable, joint in zip(chain.spec.variables, sub_chain.joints):
        if variable not in chain.limits and np.isfinite(joint.lower) and np.isfinite(joint.upper):
            chain.limits[variable] = [joint.lower, joint.upper]


def _link(spec: str) -> str:
    """Scenario link spec → scene link spec (the same grammar; the world is the scene root)."""
    return ROOT if spec == WORLD else spec


def build_scene(scenario: Scenario) -> BuiltScene:
    """Compose the scene of ``scenario`` and close its circuits at the initial configuration."""
    planar = scenario.spec.screw_system == "planar"
    scene = Scene(scenario.spec.screw_system)
    scene_name: dict[str, str] = {}
    for index, chain in enumerate(scenario.chains):
        key = ("chains", index)
        try:
            sub_chain = _sub_chain(chain, planar, scenario.file)
            if sub_chain.dof != len(chain.spec.variables):
                raise ScenarioError(scenario.file, (*key, "variables"),
                                    f"the chain has {sub_chain.dof} joints, "
                                    f"{len(chain.spec.variables)} variables are named")
            start = chain.spec.initial or chain.spec.initial_guess
            scene.add_chain(chain.name, sub_chain, base=_link(chain.spec.base),
                            end=None if chain.spec.end is None else _link(chain.spec.end),
                            mount=mount_transform(chain.spec.mount), positions=start)
        except FileLimitError as error:  # the URDF a chain's params name
            raise ScenarioError(scenario.file, (*key, "params", "file"), str(error)) from None
        except (KinematicsError, FileNotFoundError, ValueError) as error:
            if isinstance(error, ScenarioError):
                raise
            raise ScenarioError(scenario.file, key, f"cannot build chain {chain.name!r}: {error}") from None
        scene_name.update(zip(chain.spec.variables, (f"{chain.name}.{j}" for j in sub_chain.names)))
        _complete_limits(chain, sub_chain)
    built = BuiltScene(scenario, scene, scene_name)
    _close_initial_configuration(built)
    return built


def load_and_build(spec: str) -> BuiltScene:
    """Load the scenario a node's ``scenario`` parameter names (path or ``package://``) and build its scene."""
    return build_scene(load_scenario(resolve_scenario_file(spec)))


def _close_initial_configuration(built: BuiltScene) -> None:
    """Solve the variables without ``initial`` so that every circuit closes (Gauss–Newton)."""
    scenario, scene = built.scenario, built.scene
    free_chains = [c for c in scenario.chains if c.spec.initial is None and (c.virtual or c.spec.initial_guess)]
    free = built.scene_names(v for c in free_chains for v in c.spec.variables)
    real_free = [c for c in free_chains if not c.virtual]
    if not real_free:
        scene.close_virtual_chains()
    residual = close_circuits(scene, scene.indices(free))
    if residual > CLOSURE_TOLERANCE:
        names = [c.name for c in free_chains] or [c.name for c in scenario.chains]
        index = scenario.chains.index(free_chains[0]) if free_chains else 0
        raise ScenarioError(scenario.file, ("chains", index),
                            f"unreachable initial configuration: the circuits do not close (max error "
                            f"{residual:.3g} m or rad) solving chains {names}; check 'initial' and 'initial_guess'")


def _max_closure_error(scene: Scene) -> float:
    errors = scene.closure_errors()
    return float(np.max(np.abs(errors))) if errors.size else 0.0


def close_circuits(scene: Scene, free: np.ndarray) -> float:
    """Close every circuit of ``scene`` by Gauss–Newton over columns ``free``; the max |closure error| left.

    Minimum-norm least-squares steps on the closure errors (finite-difference Jacobian), from the
    scene's positions, at most :data:`MAX_NEWTON_ITERATIONS`; the scene is left at the last iterate,
    its solved angles wrapped to (−π, π]. Without free columns: the scene's closure error as it is.
    """
    if not free.size:
        return _max_closure_error(scene)
    q = scene.positions.copy()
    for _ in range(MAX_NEWTON_ITERATIONS):
        scene.set_positions(q)
        error = scene.closure_errors().ravel()
        if not error.size or np.max(np.abs(error)) <= CLOSURE_TOLERANCE:
            break
        jacobian = np.empty((error.size, free.size))
        for k, column in enumerate(free):
            shifted = q.copy()
            shifted[column] += FINITE_DIFFERENCE_STEP
            scene.set_positions(shifted)
            jacobian[:, k] = (scene.closure_errors().ravel() - error) / FINITE_DIFFERENCE_STEP
        q[free] -= np.linalg.lstsq(jacobian, error, rcond=None)[0]
        if not np.all(np.isfinite(q)):
            break
    if not np.all(np.isfinite(q)):
        return float("inf")
    solved_angles = free[scene.revolute_mask[free]]
    q[solved_angles] = wrap_angle(q[solved_angles])  # same pose, angles in (-π, π]
    scene.set_positions(q)
    return _max_closure_error(scene)
