"""Thesis scenes (App. C, ch. 7) and spatial UVMS scenes built with the library.

Every builder returns a :class:`PartitionedScene`: the scene (positions set and virtual
chains closed), the partition the thesis uses, and a description.  Dimensions follow DIGEST §5:
l_v3 = 2.65 m, arm links 2.0, 2.0, 2.15 m (§5.1, the value consistent with Eq. 7.1).
Values the thesis does not give (two-arm mounts y_m, §7.4 dimensions, initial joints) are
chosen here and flagged in the docstrings.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .reference import QuinticPath
from .scene import Scene
from .screws import homogeneous, planar_pose, rot_z, translation
from .solver import DaviesSolver
from .subchains import (
    ChainRole,
    SubChain,
    planar_cartesian,
    planar_polar,
    planar_serial,
    serial_from_dh,
    spatial_cartesian_rpy,
    vehicle_6dof,
    vehicle_planar,
)

L_V3 = 2.65                 # vehicle reference point c to arm base (Listing 3, Table 16)
ARM_LINKS = (2.0, 2.0, 2.15)  # l_m1, l_m2, l_m3 (Listing 3; l_m3 = 2.15 matches Eq. 7.1)
Q_M0 = (-0.1745, 2.0944, -0.3491)  # Listing 2 initial arm joints (−10°, 120°, −20°)


@dataclass
class PartitionedScene:
    """A scene with its partition (primary variables, pseudo-inverse weights) and where in the thesis it is."""

    name: str
    reference: str
    scene: Scene
    primary: list[str]
    description: str = ""
    weights: dict[str, float] = field(default_factory=dict)

    def solver(self, **kwargs) -> DaviesSolver:
        """A Davies solver with this scene's partition and weights."""
        return DaviesSolver(self.scene, self.primary, weights=self.weights or None, **kwargs)


def planar_arm_ik(base: np.ndarray, links: Sequence[float], target: np.ndarray, elbow: float = 1.0) -> np.ndarray:
    """Joint angles of a planar RRR arm with base pose ``base`` reaching planar pose ``target``.

    Wrist = target − l₃·(cos φ, sin φ); two-link IK with sign(q₂) = ``elbow``.
    """
    local = np.linalg.inv(base) @ target
    phi = np.arctan2(local[1, 0], local[0, 0])
    wx, wy = local[0, 3] - links[2] * np.cos(phi), local[1, 3] - links[2] * np.sin(phi)
    c2 = (wx ** 2 + wy ** 2 - links[0] ** 2 - links[1] ** 2) / (2 * links[0] * links[1])
    if abs(c2) > 1.0:
        raise ValueError(f"target out of reach (cos q2 = {c2:.3f})")
    q2 = elbow * np.arccos(c2)
    q1 = np.arctan2(wy, wx) - np.arctan2(links[1] * np.sin(q2), links[0] + links[1] * np.cos(q2))
    return np.array([q1, q2, phi - q1 - q2])


def _arm(scene: Scene, name: str, vehicle: str, y_m: float = 0.0, links: Sequence[float] = ARM_LINKS,
         q: Sequence[float] = Q_M0) -> None:
    """Arm mounted at (l_v3, y_m) in the vehicle frame (C.30, C.89)."""
    scene.add_chain(name, planar_serial(links), base=vehicle, mount=translation(L_V3, y_m), positions=q)


def uvms_one_arm(q_v: Sequence[float] = (0.0, 0.0, 0.0), q_m: Sequence[float] = Q_M0) -> PartitionedScene:
    """C.3.1 / §7.1: one UVMS, one RRR arm, task chain t closing on the end-effector (C.45–C.52)."""
    s = Scene("planar")
    s.add_chain("v", vehicle_planar(), positions=q_v)
    _arm(s, "m", "v", q=q_m)
    s.add_chain("t", planar_cartesian(), end="m")
    s.close_virtual_chains()
    return PartitionedScene("one UVMS, one arm", "C.3.1 / §7.1", s, ["v", "t"],
                            "stationary vehicle: secondary m (C.52)")


def uvms_one_arm_obstacle(obstacle: Sequence[float] = (3.0, -1.0), link: str = "m:1") -> PartitionedScene:
    """§4.1.4 / Eq. 4.21: C.3.1 plus an RPR obstacle-distance chain from an obstacle point to arm link 1
    (its frame is at the elbow, joint 2; link 2's frame is the wrist, which the task already fixes).

    The imposed distance is o.rho; the arm alone cannot also keep the task, so the vehicle is
    secondary (4.21): primary t and o.rho, secondary v, m, o.alpha, o.phi.
    """
    sc = uvms_one_arm()
    s = sc.scene
    s.add_chain("o", planar_polar(ChainRole.OBSTACLE), base="world", end=link, mount=translation(*obstacle))
    s.close_virtual_chains(["o"])
    return PartitionedScene("one UVMS, one arm, obstacle", "§4.1.4 (4.13, 4.21)", s, ["t", "o.rho"],
                            "obstacle chain o on link 1 (elbow); vehicle secondary")


def uvms_two_arms(q_v: Sequence[float] = (-6.3, 0.0, 0.0), y_m: Sequence[float] = (-1.0, 1.0),
                  grasps: Sequence[Sequence[float]] = ((-0.326, -1.011, 0.0), (-0.326, 1.011, 0.0)),
                  piece: Sequence[float] = (0.0, 0.0, 0.0)) -> PartitionedScene:
    """C.3.2 / §7.2.1: one UVMS, two cooperating arms holding a piece (C.53–C.62).

    Vehicle pose, piece pose and grasps are §7.2.1's; y_m = ∓1.0 is chosen (not given).
    Arm joints come from IK on the grasps with q_m2 > 0.
    """
    s = Scene("planar")
    s.add_chain("v", vehicle_planar(), positions=q_v)
    piece_pose = planar_pose(*piece)
    for i, y in enumerate(y_m, start=1):
        _arm(s, f"m{i}", "v", y_m=y)
    for i, y in enumerate(y_m, start=1):
        s.set_positions({f"m{i}.q{k + 1}": v for k, v in enumerate(planar_arm_ik(
            s.base_pose(f"m{i}"), ARM_LINKS, piece_pose @ planar_pose(*grasps[i - 1])))})
    s.add_chain("t", planar_cartesian(), positions=piece)
    for i in range(1, len(y_m) + 1):
        s.add_chain(f"r{i}", planar_cartesian(ChainRole.GRASP), base="t", end=f"m{i}")
    s.close_virtual_chains()
    return PartitionedScene("one UVMS, two arms", "C.3.2 / §7.2.1", s, ["v", "t", "r1", "r2"],
                            "stationary vehicle, imposed piece and grasps: secondary m1, m2 (C.62)")


def _uvms_fleet(vehicles: Sequence[Sequence[float]], arms: Sequence[Sequence[float]], piece: Sequence[float],
                grasps: Sequence[Sequence[Sequence[float]]]) -> tuple[Scene, list[str]]:
    """Planar cooperative scene: vehicles v_i with arms m_i[j] (mount y offsets ``arms[i]``), piece t, grasps r."""
    s = Scene("planar")
    arm_names: list[tuple[str, np.ndarray]] = []
    piece_pose = planar_pose(*piece)
    for i, (eta, ys) in enumerate(zip(vehicles, arms), start=1):
        s.add_chain(f"v{i}", vehicle_planar(), positions=eta)
        for j, y in enumerate(ys, start=1):
            name = f"m{i}" if len(ys) == 1 else f"m{i}{j}"
            _arm(s, name, f"v{i}", y_m=y)
            arm_names.append((name, piece_pose @ planar_pose(*grasps[i - 1][j - 1])))
    for name, target in arm_names:
        s.set_positions({f"{name}.q{k + 1}": v for k, v in enumerate(planar_arm_ik(s.base_pose(name), ARM_LINKS,
                                                                                    target))})
    s.add_chain("t", planar_cartesian(), positions=piece)
    grasp_names = []
    for name, _ in arm_names:
        r = "r" + name[1:]
        s.add_chain(r, planar_cartesian(ChainRole.GRASP), base="t", end=name)
        grasp_names.append(r)
    s.close_virtual_chains()
    return s, grasp_names


def two_uvms_one_arm() -> PartitionedScene:
    """C.3.3 / §7.3.1: two UVMS with one arm each moving a piece (C.63–C.83).

    Vehicle poses, piece pose and grasps are §7.3.1's, with the digest's sign correction of
    q_r2 (x = +2.015); arm joints from IK with q_m2 > 0.
    """
    s, grasps = _uvms_fleet([(-8.25, 0.45, -0.349), (7.45, 2.05, -2.618)], [(0.0,), (0.0,)], (0.0, 0.0, 0.524),
                            [[(-2.03, 0.0, 0.0)], [(2.015, 0.0, -3.142)]])
    return PartitionedScene("two UVMS, one arm each", "C.3.3 / §7.3", s, ["v1", "v2", "t", *grasps],
                            "stationary vehicles: secondary m1, m2")


def two_uvms_two_arms() -> PartitionedScene:
    """C.3.4 / §7.4.1: two UVMS with two arms each holding a structure (C.84–C.126).

    §7.4's UVMS dimensions are not given and its grasps are unreachable with §7.1's
    dimensions (DIGEST §5.9), so the vehicle poses are chosen here (both facing a piece at
    the origin, y_m = ∓1.0) with grasps on the 1.75 m-radius cylinder of §7.4.1.
    """
    vehicles = [(-6.4, 1.5, -0.1), (6.4, 1.5, -3.04)]
    grasps = [[(-1.75, -0.6, 0.0), (-1.75, 0.6, 0.0)], [(1.75, 0.6, np.pi), (1.75, -0.6, np.pi)]]
    s, names = _uvms_fleet(vehicles, [(-1.0, 1.0), (-1.0, 1.0)], (0.0, 0.0, 0.0), grasps)
    return PartitionedScene("two UVMS, two arms each", "C.3.4 / §7.4.1", s, ["v1", "v2", "t", *names],
                            "stationary vehicles: secondary m11, m12, m21, m22 (C.126)")


def planar_scenarios() -> list[PartitionedScene]:
    """All planar thesis scenes (C.3.1–C.3.4 = §7.1, §7.2.1, §7.3, §7.4.1) plus the obstacle scene."""
    return [uvms_one_arm(), uvms_two_arms(), two_uvms_one_arm(), two_uvms_two_arms(), uvms_one_arm_obstacle()]


# ------------------------------------------------------------------------------------- §7.1.1 task
CLIK_GAINS_711 = {"t.x": 100.0, "t.y": 100.0, "t.psi": 10.0}  # K_p of §7.1.1 (Listing 8)


def section_711_reference(scene: Scene, repetitions: int = 2, stroke: float = 2.2,
                          segment: float = 8.0) -> QuinticPath:
    """§7.1.1 reference over the primaries [v; t]: stationary vehicle, end-effector 1→2→1→2→1.

    Starts at the actual end-effector pose of the initial joints (Eq. 7.1 rounds it to
    (3.935, 3.682, 1.571)); point 2 is 2.2 m further along inertial x; 8 s per leg.
    """
    v0 = scene.positions[scene.chain_slice("v")]
    p1 = scene.positions[scene.chain_slice("t")]
    p2 = p1 + np.array([stroke, 0.0, 0.0])
    points = [p1, p2] * repetitions + [p1]
    return QuinticPath(np.arange(len(points)) * segment, np.array([np.concatenate([v0, p]) for p in points]))


# ------------------------------------------------------------------------------------- spatial scenes
def ur5_arm() -> SubChain:
    """UR5 from its standard DH parameters (Universal Robots, "DH parameters for calculations of
    kinematics and dynamics"): d1 = 0.089159, a2 = −0.425, a3 = −0.39225, d4 = 0.10915,
    d5 = 0.09465, d6 = 0.0823 m; α = (π/2, 0, 0, π/2, −π/2, 0)."""
    rows = [(0.0, np.pi / 2, 0.089159, 0.0), (-0.425, 0.0, 0.0, 0.0), (-0.39225, 0.0, 0.0, 0.0),
            (0.0, np.pi / 2, 0.10915, 0.0), (0.0, -np.pi / 2, 0.09465, 0.0), (0.0, 0.0, 0.0823, 0.0)]
    return serial_from_dh(rows, description="UR5 (standard DH)")


UR5_Q0 = (0.3, -1.2, 1.4, -1.6, -1.4, 0.2)


def spatial_uvms(n_vehicles: int = 1, arms_per_vehicle: int = 1, arm: SubChain | None = None) -> PartitionedScene:
    """Spatial scene: ``n_vehicles`` 6-DOF vehicles (PPPS, SNAME) on a 3 m circle facing the origin,
    each with ``arms_per_vehicle`` arms (UR5 by default) mounted under the bow.

    One vehicle with one arm: a PPPS task chain closes on the end-effector (spatial C.3.1).
    Otherwise a PPPS piece chain t from the world and PPPS grasp chains r from the piece to
    every end-effector (spatial C.3.2–C.3.4).  Partition: stationary vehicles, imposed piece
    and grasps, secondary arms (block-diagonal N_s, one 6 × 6 block per arm).
    """
    arm = arm or ur5_arm()
    s = Scene("spatial")
    arms = []
    for i in range(1, n_vehicles + 1):
        ang = 2 * np.pi * (i - 1) / n_vehicles
        eta = (-3.0 * np.cos(ang), -3.0 * np.sin(ang), 0.1 * i, ang, 0.05, -0.03)
        s.add_chain(f"v{i}", vehicle_6dof(), positions=eta)
        for j in range(1, arms_per_vehicle + 1):
            y = 0.0 if arms_per_vehicle == 1 else 0.5 * (2 * j - 1 - arms_per_vehicle)
            name = f"m{i}" if arms_per_vehicle == 1 else f"m{i}{j}"
            s.add_chain(name, arm, base=f"v{i}", mount=homogeneous(rot_z(0.1 * j), (0.9, y, -0.4)),
                        positions=np.array(UR5_Q0[: arm.dof]) + 0.05 * j)
            arms.append(name)
    if n_vehicles == 1 and arms_per_vehicle == 1:
        s.add_chain("t", spatial_cartesian_rpy(), end=arms[0])
        s.close_virtual_chains()
        return PartitionedScene("spatial UVMS, one arm", "spatial C.3.1", s, ["v1", "t"], "secondary m1")
    s.add_chain("t", spatial_cartesian_rpy(), positions=(0.0, 0.0, -0.5, 0.2, 0.0, 0.0))
    grasps = []
    for name in arms:
        r = "r" + name[1:]
        s.add_chain(r, spatial_cartesian_rpy(ChainRole.GRASP), base="t", end=name)
        grasps.append(r)
    s.close_virtual_chains()
    vehicles = [f"v{i}" for i in range(1, n_vehicles + 1)]
    return PartitionedScene(f"spatial {n_vehicles} UVMS x {arms_per_vehicle} arms", "spatial C.3.2-C.3.4", s,
                            vehicles + ["t"] + grasps, "stationary vehicles: secondary arms")


@dataclass(frozen=True)
class TaskRun:
    """Summary of a simulated task."""

    max_position_error: float   # max ‖p_e − p_d‖ over the run (m), end-effector from the arm's DK
    max_heading_error: float    # max |ψ_e − ψ_d| (rad)
    max_residual: float         # max ‖N q̇‖ of the solves
    max_condition: float        # max condition number of N_s
    min_q_m2: float             # closest approach of the elbow singularity q_m2 = 0 (rad)
    steps: int


def run_section_711(method: str = "euler", dt: float = 0.01, duration: float = 32.0,
                    error_chain_gain: float | None = None) -> TaskRun:
    """Simulate the §7.1.1 straight-line task (DIGEST §5.2) with this library only.

    Stationary vehicle at the origin; primary v, t; secondary m (N_s 3 × 3); CLIK with
    K_p = diag(100, 100, 10) on t (Eq. 7.2), or — if ``error_chain_gain`` is given — the
    error-chain closure of A.21 with K_e = gain·I instead of CLIK.
    """
    from .integration import ClikIntegrator, ErrorChainClosure

    sc = uvms_one_arm()
    scene = sc.scene
    reference = section_711_reference(scene)
    solver = sc.solver()
    if error_chain_gain is None:
        integ = ClikIntegrator(solver, CLIK_GAINS_711, method)
    else:
        integ = ClikIntegrator(solver, None, method, ErrorChainClosure(scene, error_chain_gain))
    q2 = scene.indices(["m.q2"])[0]
    steps = int(round(duration / dt))
    max_p = max_h = max_res = max_cond = 0.0
    min_q2 = np.inf
    t = 0.0
    for k in range(steps):
        res = integ.step(t, dt, reference).solve
        t = (k + 1) * dt
        ee = scene.link_pose("m")
        qd = reference(t)[0][3:]
        max_p = max(max_p, float(np.hypot(ee[0, 3] - qd[0], ee[1, 3] - qd[1])))
        max_h = max(max_h, abs(float(np.arctan2(ee[1, 0], ee[0, 0]) - qd[2])))
        max_res = max(max_res, res.residual)
        max_cond = max(max_cond, res.condition)
        min_q2 = min(min_q2, float(scene.positions[q2]))
    return TaskRun(max_p, max_h, max_res, max_cond, min_q2, steps)
