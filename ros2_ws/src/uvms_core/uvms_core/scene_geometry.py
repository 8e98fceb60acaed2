"""Where the parts of a scene are: the geometry that a picture or a 3D view of the scene draws.

Everything is in the world frame of the scene (m, 4×4 homogeneous poses):

- a vehicle is a box in its body frame, from :data:`VEHICLE_TAIL` behind its
  reference point to its foremost arm mount, :data:`VEHICLE_HALF_WIDTH` beyond
  its outermost mounts, :data:`VEHICLE_HALF_HEIGHT` above and below;
- an arm is the polyline through its base and the origins of its link frames
  (the last one is the end effector);
- the task frame is the end of the task chain: the end-effector or object pose
  the task imposes (thesis §4.1.1), and the grasps are the ends of the grasp
  chains (the end effectors seen from the object, §4.1.2);
- an obstacle is its centre and the safe distance around it (§4.1.4).

:func:`scene_geometry` reads it from a scene at given positions; the review's
pictures and the scene-view node's markers are both drawn from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from uvms_core.scene_builder import BuiltScene

VEHICLE_TAIL = 1.0            # m: box this far behind the vehicle reference point
VEHICLE_HALF_WIDTH = 0.6      # m: box half width beyond the outermost arm mount
VEHICLE_HALF_HEIGHT = 0.3     # m: box half height above and below the reference point
VEHICLE_MIN_FRONT = 0.5       # m: box at least this far ahead of the reference point


@dataclass(frozen=True)
class VehicleBox:
    """A vehicle drawn as a box: ``pose`` of its reference frame in the world, box corners in that frame (m)."""

    name: str
    pose: np.ndarray       # (4, 4) world pose of the vehicle frame
    low: np.ndarray        # (3,) body-frame corner, least x, y, z
    high: np.ndarray       # (3,) body-frame corner, greatest x, y, z

    @property
    def size(self) -> np.ndarray:
        """(3,) edge lengths along the body axes (m)."""
        return self.high - self.low

    def centre_pose(self) -> np.ndarray:
        """(4, 4) world pose of the box centre (the vehicle's orientation)."""
        centre = np.eye(4)
        centre[:3, 3] = (self.low + self.high) / 2
        return self.pose @ centre

    def outline(self) -> np.ndarray:
        """(5, 3) closed outline of the box in the plane z = 0 of the vehicle frame, in the world (m)."""
        (x0, y0, _), (x1, y1, _) = self.low, self.high
        corners = np.array([[x0, y0, 0, 1], [x1, y0, 0, 1], [x1, y1, 0, 1], [x0, y1, 0, 1], [x0, y0, 0, 1]])
        return (self.pose @ corners.T).T[:, :3]


@dataclass(frozen=True)
class ArmPoints:
    """An arm: its base and the origin of every link frame, in order (``points[-1]`` is the end effector)."""

    name: str
    points: np.ndarray     # (dof + 1, 3) world positions (m)
    end_pose: np.ndarray   # (4, 4) world pose of the last link frame


@dataclass(frozen=True)
class Obstacle:
    """An obstacle point and the distance every arm keeps from it (m)."""

    name: str
    centre: np.ndarray     # (3,)
    safe_distance: float


@dataclass(frozen=True)
class SceneGeometry:
    """The parts of a scene at one configuration (world frame, m)."""

    vehicles: list[VehicleBox]
    arms: list[ArmPoints]
    task_frame: np.ndarray | None      # (4, 4) end of the task chain, None without one
    grasps: list[np.ndarray]           # (3,) end of every grasp chain
    obstacles: list[Obstacle] = field(default_factory=list)

    @property
    def task_position(self) -> np.ndarray | None:
        """(3,) origin of the task frame, None without a task chain."""
        return None if self.task_frame is None else self.task_frame[:3, 3]


def chain_roles(built: BuiltScene) -> dict[str, str]:
    """Role (vehicle, arm, task, grasp, obstacle, error) of every sub-chain."""
    return {name: built.scene.chain(name).role.value for name in built.scene.chain_names}


def virtual_variables(built: BuiltScene) -> set[str]:
    """Scenario variables of the virtual chains (task, grasp, obstacle, ...): not hardware joints."""
    return {v for c in built.scenario.chains if c.virtual for v in c.spec.variables}


def task_chain(built: BuiltScene) -> str | None:
    """The scene's task chain (the imposed pose of the end effector or object), if any."""
    return next((c.name for c in built.scenario.chains if built.scene.chain(c.name).role.value == "task"), None)


def vehicle_box_corners(built: BuiltScene, vehicle: str) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame (low, high) corners of the box of ``vehicle`` from the mounts of the arms on it (m)."""
    mounts = np.array([(c.spec.mount.x, c.spec.mount.y) for c in built.scenario.chains if c.spec.base == vehicle]
                      or [(1.0, 0.0)])
    front = max(float(np.max(mounts[:, 0])), VEHICLE_MIN_FRONT)
    half = float(np.max(np.abs(mounts[:, 1]))) + VEHICLE_HALF_WIDTH
    return (np.array([-VEHICLE_TAIL, -half, -VEHICLE_HALF_HEIGHT]),
            np.array([front, half, VEHICLE_HALF_HEIGHT]))


def scenario_obstacles(built: BuiltScene, moved: Mapping[str, Sequence[float]] | None = None) -> list[Obstacle]:
    """The scenario's obstacles, at the positions of ``moved`` (name → point) where given (m)."""
    out = []
    for obstacle in built.scenario.spec.obstacles:
        position = list(moved[obstacle.name]) if moved and obstacle.name in moved else list(obstacle.position)
        centre = np.array(position + [0.0] * (3 - len(position)), dtype=float)
        out.append(Obstacle(obstacle.name, centre, float(obstacle.safe_distance)))
    return out


def scene_geometry(built: BuiltScene, q: np.ndarray | None = None,
                   moved_obstacles: Mapping[str, Sequence[float]] | None = None) -> SceneGeometry:
    """The parts of ``built``'s scene at scene positions ``q`` (m, rad; the scene's own when None).

    ``q`` is left set in the scene. Obstacles are the scenario's, at ``moved_obstacles`` where given.
    """
    scene = built.scene
    if q is not None:
        scene.set_positions(q)
    arms, vehicles, grasps = [], [], []
    task_frame = None
    for chain in built.scenario.chains:
        name = chain.name
        role = scene.chain(name).role.value
        if role == "arm":
            dof = scene.chain(name).dof
            end = scene.link_pose(f"{name}:{dof}")
            points = [scene.base_pose(name)[:3, 3]] + [scene.link_pose(f"{name}:{k}")[:3, 3] for k in range(1, dof)]
            arms.append(ArmPoints(name, np.array(points + [end[:3, 3]]), end))
        elif role == "vehicle":
            low, high = vehicle_box_corners(built, name)
            vehicles.append(VehicleBox(name, scene.link_pose(name), low, high))
        elif role == "task":
            task_frame = scene.link_pose(f"{name}:{scene.chain(name).dof}")
        elif role == "grasp":
            grasps.append(scene.link_pose(f"{name}:{scene.chain(name).dof}")[:3, 3])
    return SceneGeometry(vehicles, arms, task_frame, grasps, scenario_obstacles(built, moved_obstacles))
