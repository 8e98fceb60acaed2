"""Mobility and rank report of every thesis scenario (``python -m uvms_core.kinematics.report``).

For each scene: screw-system order λ, gross DOF F_b, circuits l, constraints λl, mobility
F_N = F_b − λl (§A.3.1), rank of N, the thesis partition and the rank / condition number of
its N_s.  ``--task`` also runs the §7.1.1 task with Euler and RK4 and prints the maximum
end-effector errors.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

from .scenarios import PartitionedScene, planar_scenarios, run_section_711, spatial_uvms


@dataclass(frozen=True)
class ScenarioReport:
    """Network figures of one scenario."""

    name: str
    reference: str
    order: int
    dof: int
    circuits: int
    constraints: int
    mobility: int
    rank_n: int
    primary: int
    secondary: int
    rank_ns: int
    condition_ns: float


def analyse(sc: PartitionedScene) -> ScenarioReport:
    """Compute the report row of a scenario at its configuration."""
    s = sc.scene
    solver = sc.solver()
    part = solver.partition
    res = solver.solve(np.zeros(len(part.primary)))
    return ScenarioReport(sc.name, sc.reference, s.order, s.dof, s.n_circuits, s.order * s.n_circuits, s.mobility,
                          int(np.linalg.matrix_rank(s.network_matrix())), len(part.primary), len(part.secondary),
                          res.rank, res.condition)


def all_scenarios() -> list[PartitionedScene]:
    """Planar thesis scenes, the obstacle scene, and the spatial UVMS scenes."""
    return planar_scenarios() + [spatial_uvms(1, 1), spatial_uvms(1, 2), spatial_uvms(2, 1), spatial_uvms(2, 2)]


def format_table(rows: list[ScenarioReport]) -> str:
    """Markdown table of report rows."""
    head = "| scenario | thesis | λ | F_b | l | λl | F_N | rank N | #p | #s | rank N_s | cond N_s |"
    sep = "|---|---|---|---|---|---|---|---|---|---|---|---|"
    body = [f"| {r.name} | {r.reference} | {r.order} | {r.dof} | {r.circuits} | {r.constraints} | {r.mobility} | "
            f"{r.rank_n} | {r.primary} | {r.secondary} | {r.rank_ns} | {r.condition_ns:.1f} |" for r in rows]
    return "\n".join([head, sep, *body])


def main(argv: list[str] | None = None) -> int:
    """CLI entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", action="store_true", help="also run the §7.1.1 task (Euler and RK4, Δt = 0.01 s)")
    args = parser.parse_args(argv)
    print(format_table([analyse(sc) for sc in all_scenarios()]))
    if args.task:
        for method in ("euler", "rk4"):
            run = run_section_711(method)
            print(f"§7.1.1 {method:5s} Δt = 0.01 s, K_p = diag(100, 100, 10): "
                  f"max EE error {run.max_position_error:.3e} m, "
                  f"max heading error {run.max_heading_error:.1e} rad, min q_m2 {run.min_q_m2:.4f} rad, "
                  f"max ‖N q̇‖ {run.max_residual:.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
