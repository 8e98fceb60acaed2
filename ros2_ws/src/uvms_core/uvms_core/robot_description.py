"""A URDF of a scenario's hardware (vehicles and arms), generated from the screws of its scene.

Every joint of the URDF is a scenario hardware variable under its own name
(``q_v1``, ``q_m1``, ...), so the suite's ``/uvms/joint_states`` drive it as
they are (``robot_state_publisher``, RViz's RobotModel). Virtual chains (task,
grasp, obstacle) are not hardware and are left out.

Construction, per sub-chain in scenario order (a chain's base comes before it):
at the reference configuration q = 0 every joint frame of a chain is aligned
with the chain's base frame; joint k's frame sits on its screw axis, at
``s × v`` for a revolute joint ``[s; v]`` with ``v = s_o × s`` (thesis Eq. A.4:
the point of the axis nearest the base origin), and on the previous joint's
point for a prismatic one (Eq. A.5). Rotating joint k about ``s`` through that
point moves every later frame by ``exp(ξ̂_k q_k)``, so the URDF's forward
kinematics is the scene's product of exponentials (Eq. A.10). Fixed joints
then place the scene's link frames (``link_poses``, the frames the scenario
calls ``<chain>:<k>``) and the mounts of the chains built on them (Eq. 4.18).

Link names: ``<chain>_base`` (the chain's base frame), ``<chain>_axis_<k>``
(the frame moved by joint k), ``<chain>_link_<k>`` (the scene's link k;
``<chain>_link_<dof>`` is the end effector, or the vehicle frame). The root is
``world``. Visuals: a cylinder between successive joint points, a box for each
vehicle (:func:`uvms_core.scene_geometry.vehicle_box_corners`).

URDF requires limits on revolute and prismatic joints: a revolute joint
without limits is ``continuous``; any other joint gets ±:data:`UNLIMITED_TRAVEL`
on a side its limits leave open (a vehicle's travel along an inertial axis).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ElementTree

import numpy as np
import pinocchio

from uvms_core.kinematics.joints import JointKind
from uvms_core.scene_builder import BuiltScene, mount_transform
from uvms_core.scene_geometry import vehicle_box_corners

WORLD_LINK = "world"
UNLIMITED_TRAVEL = 1.0e6     # m or rad: the limit a joint gets on a side the scenario leaves open
LINK_RADIUS = 0.05           # m: radius of the cylinders drawn between joints
MIN_SEGMENT = 1e-9           # m: shorter segments get no cylinder


def _numbers(values: np.ndarray) -> str:
    return " ".join(f"{float(v) + 0.0:.12g}" for v in values)   # + 0.0: no "-0"


def _origin(parent: ElementTree.Element, transform: np.ndarray) -> None:
    ElementTree.SubElement(parent, "origin", xyz=_numbers(transform[:3, 3]),
                           rpy=_numbers(pinocchio.rpy.matrixToRpy(transform[:3, :3])))


def _translation(offset: np.ndarray) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, 3] = offset
    return transform


def _cylinder(link: ElementTree.Element, start: np.ndarray, end: np.ndarray) -> None:
    """A cylinder visual from ``start`` to ``end`` in the frame of ``link`` (m)."""
    direction = end - start
    length = float(np.linalg.norm(direction))
    if length < MIN_SEGMENT:
        return
    z = direction / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    frame = np.eye(4)
    frame[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    frame[:3, 3] = (start + end) / 2
    visual = ElementTree.SubElement(link, "visual")
    _origin(visual, frame)
    geometry = ElementTree.SubElement(visual, "geometry")
    ElementTree.SubElement(geometry, "cylinder", radius=f"{LINK_RADIUS:g}", length=f"{length:.12g}")


def _box(link: ElementTree.Element, low: np.ndarray, high: np.ndarray) -> None:
    visual = ElementTree.SubElement(link, "visual")
    _origin(visual, _translation((low + high) / 2))
    geometry = ElementTree.SubElement(visual, "geometry")
    ElementTree.SubElement(geometry, "box", size=_numbers(high - low))


def _fixed(robot: ElementTree.Element, name: str, parent: str, child: str, transform: np.ndarray) -> None:
    joint = ElementTree.SubElement(robot, "joint", name=name, type="fixed")
    ElementTree.SubElement(joint, "parent", link=parent)
    ElementTree.SubElement(joint, "child", link=child)
    _origin(joint, transform)


def _parent_link(built: BuiltScene, base: str) -> str:
    """The URDF link of a scenario base spec: ``world``, ``<chain>`` (its end) or ``<chain>:<k>``."""
    if base == WORLD_LINK:
        return WORLD_LINK
    chain, _, k = base.partition(":")
    k = k or str(built.scene.chain(chain).dof)
    return f"{chain}_base" if k == "0" else f"{chain}_link_{k}"


def frame_pose(built: BuiltScene, frame: str) -> np.ndarray | None:
    """Pose (4×4, world) of the URDF frame ``frame`` now: ``world`` (or ''), ``<chain>_base`` (the chain's
    base frame) or ``<chain>_link_<k>`` (the scene's link k of the chain); None for any other name."""
    if frame in ("", WORLD_LINK):
        return np.eye(4)
    chains = set(built.scene.chain_names)
    base = re.fullmatch(r"(.+)_base", frame)
    if base and base.group(1) in chains:
        return built.scene.base_pose(base.group(1))
    link = re.fullmatch(r"(.+)_link_(\d+)", frame)
    if link and link.group(1) in chains and 1 <= int(link.group(2)) <= built.scene.chain(link.group(1)).dof:
        return built.scene.link_pose(f"{link.group(1)}:{link.group(2)}")
    return None


def robot_description(built: BuiltScene) -> str:
    """The URDF (XML text) of the vehicles and arms of ``built`` (m, rad; joint names = scenario variables)."""
    scenario, scene = built.scenario, built.scene
    robot = ElementTree.Element("robot", name=scenario.spec.name.split()[0].replace("/", "_") or "uvms")
    ElementTree.SubElement(robot, "link", name=WORLD_LINK)
    for chain in scenario.chains:
        if chain.virtual:
            continue
        name, sub_chain = chain.name, scene.chain(chain.name)
        ElementTree.SubElement(robot, "link", name=f"{name}_base")
        _fixed(robot, f"{name}_mount", _parent_link(built, chain.spec.base or WORLD_LINK), f"{name}_base",
               mount_transform(chain.spec.mount))
        parent, previous = f"{name}_base", np.zeros(3)
        for k, (joint, variable) in enumerate(zip(sub_chain.joints, chain.spec.variables), start=1):
            screw = np.asarray(joint.screw, dtype=float)
            bounded = np.isfinite([joint.lower, joint.upper])
            if joint.kind is JointKind.REVOLUTE:
                axis, point = screw[:3], np.cross(screw[:3], screw[3:])
                urdf_type = "revolute" if bounded.any() else "continuous"
            else:
                axis, point = screw[3:], previous
                urdf_type = "prismatic"
            axis_link = ElementTree.SubElement(robot, "link", name=f"{name}_axis_{k}")
            element = ElementTree.SubElement(robot, "joint", name=variable, type=urdf_type)
            ElementTree.SubElement(element, "parent", link=parent)
            ElementTree.SubElement(element, "child", link=f"{name}_axis_{k}")
            _origin(element, _translation(point - previous))
            ElementTree.SubElement(element, "axis", xyz=_numbers(axis / np.linalg.norm(axis)))
            if urdf_type != "continuous":
                lower = joint.lower if bounded[0] else -UNLIMITED_TRAVEL
                upper = joint.upper if bounded[1] else UNLIMITED_TRAVEL
                ElementTree.SubElement(element, "limit", lower=f"{lower:.12g}", upper=f"{upper:.12g}",
                                       effort="0", velocity="0")
            link_pose = sub_chain.link_poses[k - 1]     # the scene's link k at q = 0, in the base frame
            _cylinder(axis_link, np.zeros(3), link_pose[:3, 3] - point)
            link_name = f"{name}_link_{k}"
            link = ElementTree.SubElement(robot, "link", name=link_name)
            _fixed(robot, f"{name}_frame_{k}", f"{name}_axis_{k}", link_name,
                   _translation(-point) @ link_pose)
            parent, previous = f"{name}_axis_{k}", point
        if sub_chain.role.value == "vehicle":
            _box(link, *vehicle_box_corners(built, name))
    ElementTree.indent(robot)
    return ElementTree.tostring(robot, encoding="unicode")
