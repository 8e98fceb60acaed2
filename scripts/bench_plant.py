#!/usr/bin/env python3
"""Benchmark: simulated seconds per wall second of the dynamic plant, the kinematic plant as baseline.

For each scenario both plants hold the scenario's initial reference in guidance steps of the
scenario's Δt (the dynamic plant integrating at its ``internal_step``): the dynamic plant for
``--seconds`` of simulated time, the kinematic plant for ``BASELINE_FACTOR`` times longer (its
steps take microseconds, so a short run would time the clock). The median over ``--repeats``
runs is printed as a table.

    .venv/bin/python scripts/bench_plant.py [--seconds 2] [--repeats 5] [scenario ...]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for package in ("uvms_guidance", "uvms_mission", "uvms_sim"):
    sys.path.insert(0, str(REPO / "ros2_ws" / "src" / package))
os.environ.setdefault("AMENT_PREFIX_PATH", str(REPO / ".venv"))  # URDF arms: example-robot-data's share folder

from uvms_core.scenario import load_scenario  # noqa: E402
from uvms_core.scene_builder import BuiltScene, build_scene  # noqa: E402
from uvms_sim.dynamics.parameters import plant_parameters  # noqa: E402
from uvms_sim.dynamics.plant import DynamicPlant  # noqa: E402
from uvms_sim.kinematic_plant import KinematicPlant  # noqa: E402

DEFAULT_SCENARIOS = ("7.1.1", "3d-ur5-mobile", "3d-panda-limits")
BASELINE_FACTOR = 50


def kinematic_plant(built: BuiltScene) -> KinematicPlant:
    """The sim node's plant of a built scenario."""
    chains = built.scenario.chains
    hardware = [v for c in chains if not c.virtual for v in c.spec.variables]
    positions = built.positions()
    return KinematicPlant(hardware, [positions[v] for v in hardware],
                          ignored=[v for c in chains if c.virtual for v in c.spec.variables])


def rate(plant: KinematicPlant | DynamicPlant, step: float, seconds: float) -> float:
    """Simulated s per wall s of ``apply_reference`` over ``seconds`` of simulated time."""
    names, target = plant.names, plant.positions
    steps = round(seconds / step)
    start = time.perf_counter()
    for _ in range(steps):
        plant.apply_reference(names, target, step)
    return steps * step / (time.perf_counter() - start)


def main() -> None:
    """Print the table of simulated s per wall s of both plants for every scenario given."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", default=DEFAULT_SCENARIOS, help="names under uvms_core/scenarios")
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated s per run")
    parser.add_argument("--repeats", type=int, default=5, help="runs per plant (the median is shown)")
    args = parser.parse_args()
    params = plant_parameters()
    print(f"internal step {params.internal_step * 1e3:g} ms, {args.seconds:g} s simulated per run, "
          f"median of {args.repeats} runs")
    print("| scenario | DOF | Δt (s) | kinematic (sim s / wall s) | dynamic (sim s / wall s) "
          "| dynamic substeps / wall s |")
    print("|---|---|---|---|---|---|")
    for name in args.scenarios:
        scenario = load_scenario(REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / f"{name}.yaml")
        step = scenario.spec.time.step
        kinematic = statistics.median(
            rate(kinematic_plant(build_scene(scenario)), step, BASELINE_FACTOR * args.seconds)
            for _ in range(args.repeats))
        dynamic = statistics.median(rate(DynamicPlant(build_scene(scenario), params), step, args.seconds)
                                    for _ in range(args.repeats))
        dof = DynamicPlant(build_scene(scenario), params).uvms.model.nv
        print(f"| {name} | {dof} | {step:g} | {kinematic:,.0f} | {dynamic:.2f} "
              f"| {dynamic / params.internal_step:,.0f} |")


if __name__ == "__main__":
    main()
