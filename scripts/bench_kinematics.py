#!/usr/bin/env python3
"""Benchmark of one guidance solve: screw refresh + N assembly + partitioned Davies solve.

Usage: .venv/bin/python scripts/bench_kinematics.py [--quick]

For every scene, every timed call perturbs all positions (so the screws must be refreshed),
assembles N and solves the thesis partition.  The naive baseline, measured in the same run,
rebuilds the scene from its sub-chains each tick (graph, circuits, layout), assembles N with
the literal Eq. A.17 and solves with a dense Moore–Penrose pseudo-inverse of N_s.
Prints median and 90th-percentile times per solve and the median speed-up.

Then the peers on the spatial vehicle + UR5 scene, timed in the same process and interleaved with
the suite's solve of that scene (both sides use example-robot-data's UR5 URDF, mounted as in
:func:`spatial_uvms`).  Per solve, every side takes perturbed positions, computes its velocities
for a 6-D end-effector task and integrates one step (dt = 0.01 s):

- suite: ``set_position_values`` + :meth:`DaviesSolver.solve` + Euler step, with the scene's own
  partition (stationary vehicle, square N_s of the arm) and with a redundant one (primary t only,
  secondary vehicle + arm, weighted pseudo-inverse of the 6 × 12 N_s);
- Pinocchio: free-flyer root (``JointModelFreeFlyer``) with the UR5 appended (``pin.appendModel``),
  ``computeFrameJacobian`` of ``tool0``, weighted damped pseudo-inverse of the 6 × 12 Jacobian,
  ``pin.integrate``;
- pink (when installed): QP differential IK on the same model, a ``FrameTask`` on ``tool0`` and a
  ``PostureTask``, ``solve_ik`` with quadprog, ``Configuration.integrate``.

Each side runs ``repeats`` blocks of solves, the sides' blocks interleaved (order rotated per
repeat); the figure is the median over the blocks of each block's median, and the ratio is the
suite's figure over the peer's (below 1: the suite is faster).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # single-threaded BLAS, as in a guidance node; fair to both sides

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ros2_ws" / "src" / "uvms_core"))

from uvms_core.kinematics import DaviesSolver, Scene, homogeneous, network_matrix_dense, serial_from_urdf  # noqa: E402
from uvms_core.kinematics.scenarios import PartitionedScene, spatial_uvms, two_uvms_two_arms, uvms_one_arm  # noqa: E402
from uvms_core.kinematics.screws import rot_z  # noqa: E402

UR5_URDF = Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages" / \
    "cmeel.prefix" / "share" / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"
TOOL = "tool0"
MOUNT = homogeneous(rot_z(0.1), (0.9, 0.0, -0.4))  # spatial_uvms' mount of arm 1 under the bow
DT = 0.01                                           # integration step of every side (s)
VEHICLE_WEIGHT = 10.0                               # pseudo-inverse weight of the vehicle's variables (arm: 1)
TWIST = np.array([0.05, -0.02, 0.03, 0.1, -0.05, 0.08])  # end-effector task rates


def percentiles(samples: list[float]) -> tuple[float, float]:
    """Median and 90th percentile of ``samples`` (s), both in µs."""
    a = np.array(samples) * 1e6
    return float(np.median(a)), float(np.percentile(a, 90))


def bench_fast(sc: PartitionedScene, reps: int) -> tuple[float, float, float]:
    """Median and p90 (µs) of ``reps`` perturbed partitioned solves, and their largest residual."""
    s = sc.scene
    solver = sc.solver()
    part = solver.partition
    q0 = s.positions
    idx = np.arange(s.dof)
    qdot_p = np.linspace(-0.1, 0.1, len(part.primary))
    deltas = [q0 + 1e-4 * np.sin(np.arange(s.dof) + k) for k in range(16)]
    times = []
    residual = 0.0
    for k in range(reps):
        q = deltas[k % 16]
        t0 = time.perf_counter()
        s.set_position_values(idx, q)
        res = solver.solve(qdot_p)
        times.append(time.perf_counter() - t0)
        residual = max(residual, res.residual)
    return (*percentiles(times), residual)


def bench_naive(sc: PartitionedScene, reps: int) -> tuple[float, float]:
    """Median and p90 (µs) of ``reps`` naive solves: scene rebuilt, dense N, pseudo-inverse of N_s."""
    s = sc.scene
    connections = s.connections
    part = sc.solver().partition
    q0 = s.positions
    qdot_p = np.linspace(-0.1, 0.1, len(part.primary))
    times = []
    for k in range(reps):
        q = q0 + 1e-4 * np.sin(np.arange(s.dof) + k)
        t0 = time.perf_counter()
        fresh = Scene(s.system)
        for c in connections:
            fresh.add_chain(c.name, c.chain, c.base, c.end, c.mount)
        fresh.set_positions(q)
        n = network_matrix_dense(fresh.screw_matrix(), fresh.circuit_matrix)
        qdot_s = -np.linalg.pinv(n[:, part.secondary]) @ (n[:, part.primary] @ qdot_p)
        times.append(time.perf_counter() - t0)
        assert np.all(np.isfinite(qdot_s))
    return percentiles(times)


# ------------------------------------------------------------------------------------- peers
def suite_solver(redundant: bool):
    """The suite's per-solve step on spatial vehicle + UR5 (URDF): a callable of the positions q."""
    sc = spatial_uvms(1, 1, arm=serial_from_urdf(UR5_URDF, TOOL))
    s = sc.scene
    primary = ["t"] if redundant else sc.primary
    solver = DaviesSolver(s, primary, weights={"v1": VEHICLE_WEIGHT}) if redundant else sc.solver()
    n_primary = len(solver.partition.primary)
    qdot_p = np.resize(TWIST, n_primary) if redundant else np.concatenate([np.zeros(n_primary - 6), TWIST])
    idx = np.arange(s.dof)

    def step(q: np.ndarray) -> np.ndarray:
        s.set_position_values(idx, q)
        return q + DT * solver.solve(qdot_p).qdot

    return s.positions, step


def pinocchio_model():
    """Free-flyer root carrying the UR5 URDF at the suite's mount: (pinocchio, model, tool frame id)."""
    import pinocchio as pin

    root = pin.Model()
    joint = root.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    hull = root.addFrame(pin.Frame("hull", joint, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model = pin.appendModel(root, pin.buildModelFromUrdf(str(UR5_URDF)), hull, pin.SE3(MOUNT))
    return pin, model, model.getFrameId(TOOL)


def pinocchio_start(pin, model) -> np.ndarray:
    """Configuration of the peers: the suite's vehicle pose (as a free-flyer) and arm joints."""
    s = spatial_uvms(1, 1).scene
    q = pin.neutral(model)
    x, y, z, *_ = s.positions[s.chain_slice("v1")]
    q[:3] = (x, y, z)
    q[3:7] = pin.Quaternion(s.link_pose("v1")[:3, :3]).coeffs()
    q[7:13] = s.positions[s.chain_slice("m1")]
    return q


def pinocchio_solver():
    """What a Pinocchio user writes: frame Jacobian, weighted damped pseudo-inverse, ``pin.integrate``."""
    pin, model, tool = pinocchio_model()
    data = model.createData()
    w_inv = np.diag(1.0 / np.r_[np.full(6, VEHICLE_WEIGHT), np.ones(model.nv - 6)])
    damping = 1e-6

    def step(q: np.ndarray) -> np.ndarray:
        jac = pin.computeFrameJacobian(model, data, q, tool, pin.LOCAL_WORLD_ALIGNED)
        jw = w_inv @ jac.T
        v = jw @ np.linalg.solve(jac @ jw + damping * np.eye(6), TWIST)
        return pin.integrate(model, q, v * DT)

    return pinocchio_start(pin, model), step


def pink_solver():
    """pink's QP differential IK on the same model (FrameTask on the tool + PostureTask, quadprog); None
    when pink is not installed."""
    try:
        import pink
        from pink.tasks import FrameTask, PostureTask
    except ImportError:
        return None
    pin, model, tool = pinocchio_model()
    q0 = pinocchio_start(pin, model)
    configuration = pink.Configuration(model, model.createData(), q0)
    frame_task = FrameTask(TOOL, position_cost=1.0, orientation_cost=1.0)
    frame_task.set_target(configuration.get_transform_frame_to_world(TOOL) * pin.exp6(pin.Motion(TWIST * DT)))
    posture_task = PostureTask(cost=1e-3)
    posture_task.set_target(q0)
    tasks = [frame_task, posture_task]

    def step(q: np.ndarray) -> np.ndarray:
        configuration.update(q)
        velocity = pink.solve_ik(configuration, tasks, DT, solver="quadprog")
        return configuration.integrate(velocity, DT)

    return q0, step


def perturbations(q0: np.ndarray, count: int = 16) -> list[np.ndarray]:
    """``count`` positions near ``q0`` (a free-flyer quaternion, entries 3:7 of a 13-vector, renormalised)."""
    out = []
    for k in range(count):
        q = q0 + 1e-4 * np.sin(np.arange(len(q0)) + k)
        if len(q0) == 13:
            q[3:7] /= np.linalg.norm(q[3:7])
        out.append(q)
    return out


def bench_peers(reps: int, repeats: int) -> None:
    """Print the suite's solve against the Pinocchio peers, interleaved, median of ``repeats`` blocks."""
    sides = {"suite, scene's partition (N_s 6×6)": suite_solver(False),
             "suite, redundant (primary t, N_s 6×12, weighted)": suite_solver(True),
             "Pinocchio: frame Jacobian + weighted damped pinv + integrate": pinocchio_solver()}
    pink = pink_solver()
    if pink is not None:
        sides["pink: FrameTask + PostureTask, solve_ik (quadprog)"] = pink
    inputs = {name: perturbations(q0) for name, (q0, _) in sides.items()}
    blocks: dict[str, list[float]] = {name: [] for name in sides}
    names = list(sides)
    for r in range(repeats):
        for name in names[r % len(names):] + names[: r % len(names)]:
            step, qs = sides[name][1], inputs[name]
            for k in range(8):  # warm-up
                step(qs[k])
            times = []
            for k in range(reps):
                t0 = time.perf_counter()
                step(qs[k % 16])
                times.append(time.perf_counter() - t0)
            blocks[name].append(float(np.median(times)) * 1e6)
    med = {name: float(np.median(v)) for name, v in blocks.items()}
    peers = [n for n in names if not n.startswith("suite")]
    print(f"\nspatial vehicle + UR5 (URDF), 12 DOF, 6-D end-effector task: median of {repeats} interleaved blocks "
          f"of {reps} solves (µs per solve)")
    print("| side | median µs | block medians min–max µs | " + " | ".join(f"suite / {n.split(':')[0]}" for n in peers)
          + " |")
    print("|---|---|---|" + "---|" * len(peers))
    for name in names:
        ratios = " | ".join(f"{med[name] / med[p]:.2f}" if name.startswith("suite") else "" for p in peers)
        print(f"| {name} | {med[name]:.1f} | {min(blocks[name]):.1f}–{max(blocks[name]):.1f} | {ratios} |")
    if pink is None:
        print("(pink not installed: pip install pin-pink quadprog, pinned in requirements.txt)")


def main() -> int:
    """Print the timing table of every benchmark scene; 0 on success."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = parser.parse_args()
    reps, naive_reps = (300, 20) if args.quick else (3000, 100)
    peer_reps, peer_repeats = (200, 5) if args.quick else (1000, 11)
    cases = [("planar 1 UVMS", uvms_one_arm()), ("planar 2 UVMS x 2 arms", two_uvms_two_arms()),
             ("spatial vehicle + 6-DOF arm", spatial_uvms(1, 1))]
    cases += [(f"spatial {n} UVMS x 2 arms", spatial_uvms(n, 2)) for n in (1, 2, 4, 8)]
    print("| scene | N | N_s blocks | median µs | p90 µs | naive median µs | naive p90 µs | speed-up | max ‖N q̇‖ |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, sc in cases:
        med, p90, residual = bench_fast(sc, reps)
        n_med, n_p90 = bench_naive(sc, naive_reps)
        shape = "x".join(map(str, sc.scene.network_matrix().shape))
        blocks = " + ".join(f"{k}×({m}×{n})" for k, m, n in sc.solver().partition.block_shapes)
        print(f"| {label} | {shape} | {blocks} | {med:.1f} | {p90:.1f} | {n_med:.0f} | {n_p90:.0f} | "
              f"{n_med / med:.0f}x | {residual:.1e} |")
    bench_peers(peer_reps, peer_repeats)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
