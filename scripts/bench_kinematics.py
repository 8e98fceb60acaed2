#!/usr/bin/env python3
"""Benchmark of one guidance solve: screw refresh + N assembly + partitioned Davies solve.

Usage: .venv/bin/python scripts/bench_kinematics.py [--quick]

For every scene, every timed call perturbs all positions (so the screws must be refreshed),
assembles N and solves the thesis partition.  The naive baseline, measured in the same run,
rebuilds the scene from its sub-chains each tick (graph, circuits, layout), assembles N with
the literal Eq. A.17 and solves with a dense Moore–Penrose pseudo-inverse of N_s.
Prints median and 90th-percentile times per solve and the median speed-up.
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

from uvms_core.kinematics import Scene, network_matrix_dense  # noqa: E402
from uvms_core.kinematics.scenarios import PartitionedScene, spatial_uvms, two_uvms_two_arms, uvms_one_arm  # noqa: E402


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


def main() -> int:
    """Print the timing table of every benchmark scene; 0 on success."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = parser.parse_args()
    reps, naive_reps = (300, 20) if args.quick else (3000, 100)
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
