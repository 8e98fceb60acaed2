"""Mission + guidance + plant without ROS: thesis Algorithm 2 with the dynamic plant in the loop.

Per tick t_k = k Δt the same library objects as the nodes, combined as the lockstep nodes
combine them (:mod:`uvms_core.lockstep`):

1. sim: scheduled joint locks due at t_k (:class:`~uvms_sim.kinematic_plant.FaultSchedule`);
   q_a(t_k) = the plant's positions and rates;
2. mission (``mission_node``): ``observe(q_a, t_k)`` then ``verify_state`` on the measured
   state (:class:`~uvms_mission.mission_core.MissionSupervisor`); a new revision's active chain
   goes to guidance; the task samples of step k's stage stamps go through a
   :class:`~uvms_core.lockstep.ReferenceBuffer` as over DDS;
3. guidance (``guidance_node``): :meth:`GuidanceCore.step
   <uvms_core.guidance_core.GuidanceCore.step>` from q_a(t_k) gives q_r(t_{k+1});
4. plant: ``apply_reference(q_r, Δt)`` (pilotage, control and the vehicle of Algorithm 2).

So the mission's guards and guidance's CLIK see the *actual* state, as on the real system.
Recorded per tick: the task error of the actual state, ``pose(q_a(t_k))`` against q_d(t_k) —
the closure error of the mission's scene right after ``observe`` (hardware at q_a, primary task
variables at q_d), split into translation (m) and rotation (rad) rows — and the gap
|q_r(t_k) − q_a(t_k)| of every vehicle variable. Any plant with the KinematicPlant interface
can be passed in (``plant_factory``), e.g. the kinematic plant as a baseline.

Command line (the figures of docs/dynamic-plant.md)::

    python -m uvms_bringup.closed_loop ros2_ws/src/uvms_core/scenarios/7.1.1.yaml [--current 0.2 0 0] [--plant FILE]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import numpy as np

from uvms_core.guidance_core import ChainConfig, GuidanceCore
from uvms_core.lockstep import ReferenceBuffer, seconds, stage_stamps, step_nanoseconds, tick_count
from uvms_core.scenario import Scenario, load_scenario
from uvms_core.scene_builder import BuiltScene, build_scene
from uvms_mission.mission_core import MissionSupervisor
from uvms_mission.task import SwitchingMode
from uvms_sim.dynamics.parameters import read_plant_file, scenario_plant_parameters
from uvms_sim.dynamics.plant import DynamicPlant
from uvms_sim.kinematic_plant import FaultSchedule, ReferenceReport


class Plant(Protocol):
    """What the loop needs of a plant (the KinematicPlant interface)."""

    names: list[str]
    positions: list[float]
    velocities: list[float]

    def lock(self, name: str) -> None:
        """Freeze joint ``name`` where it is from now on (a joint-lock fault)."""

    def apply_reference(self, names: Sequence[str], positions: Sequence[float], step: float) -> ReferenceReport:
        """Move the named joints towards their reference positions over one step (s); report what was applied."""


@dataclass
class ClosedLoopHistory:
    """Time history of a closed-loop run (hardware variables in plant order).

    ``t`` (N+1,) s; ``actual`` / ``reference`` (N+1, n) q_a(t_k) and the reference for t_k
    (q_r(t_0) = q_a(t_0)); ``task_error_m`` / ``task_error_rad`` (N,) at each tick start;
    ``vehicle`` the vehicle variables, split into ``vehicle_linear`` (m) and ``vehicle_angular``
    (rad); ``revisions`` (t, revision) of every model change; ``held_ticks`` guidance holds.
    """

    variables: list[str]
    t: np.ndarray
    actual: np.ndarray
    reference: np.ndarray
    task_error_m: np.ndarray
    task_error_rad: np.ndarray
    vehicle_linear: list[str]
    vehicle_angular: list[str]
    revisions: list[tuple[float, int]]
    held_ticks: int

    def gap(self, names: Sequence[str]) -> np.ndarray:
        """|q_r(t_k) − q_a(t_k)| of ``names`` over time (N+1, len(names))."""
        index = [self.variables.index(n) for n in names]
        return np.abs(self.reference[:, index] - self.actual[:, index])

    @property
    def max_task_error_m(self) -> float:
        """max over the run of the translational task error (m)."""
        return float(self.task_error_m.max(initial=0.0))

    @property
    def max_task_error_rad(self) -> float:
        """max over the run of the rotational task error (rad)."""
        return float(self.task_error_rad.max(initial=0.0))

    @property
    def max_vehicle_gap_m(self) -> float:
        """max |q_r − q_a| over the vehicle's translation variables (m)."""
        return float(self.gap(self.vehicle_linear).max(initial=0.0))

    @property
    def max_vehicle_gap_rad(self) -> float:
        """max |q_r − q_a| over the vehicle's angle variables (rad)."""
        return float(self.gap(self.vehicle_angular).max(initial=0.0))


def run_closed_loop(scenario: Scenario, plant_factory: Callable[[BuiltScene], Plant],
                    switching: SwitchingMode = "smooth") -> tuple[ClosedLoopHistory, Plant]:
    """Run ``scenario`` to its end with the plant ``plant_factory(build_scene(scenario))`` in the loop.

    Returns the history and the plant (for its own records, e.g. thruster saturation).
    """
    spec = scenario.spec
    mission = MissionSupervisor(scenario, switching)
    built = build_scene(scenario)
    guidance = GuidanceCore.from_built(built)
    plant = plant_factory(build_scene(scenario))
    names = list(plant.names)
    faults = FaultSchedule([(f.at, f.lock) for f in spec.faults], names)
    step_ns = step_nanoseconds(spec.time.step)
    ticks = tick_count(spec.time.duration, spec.time.step)
    dt = spec.time.step
    translation_rows = np.array([r >= 3 for r in mission.scene.system.rows])
    vehicle_chains = [c for c in scenario.chains if c.type in ("vehicle_planar", "vehicle_spatial")]
    linear = [v for c in vehicle_chains for v in c.spec.variables[:2 if c.type == "vehicle_planar" else 3]]
    angular = [v for c in vehicle_chains for v in c.spec.variables if v not in linear]
    actual = np.empty((ticks + 1, len(names)))
    reference = np.empty((ticks + 1, len(names)))
    error_m, error_rad = np.zeros(ticks), np.zeros(ticks)
    actual[0] = reference[0] = plant.positions
    revision = 0
    revisions: list[tuple[float, int]] = []
    held = 0
    for k in range(ticks):
        t = seconds(k * step_ns)
        for joint in faults.due(t):
            plant.lock(joint)
        mission.observe(names, plant.positions, t)
        closure = np.abs(mission.scene.closure_errors())
        error_m[k] = closure[:, translation_rows].max(initial=0.0)
        error_rad[k] = closure[:, ~translation_rows].max(initial=0.0)
        mission.verify_state(t, dict(zip(names, plant.velocities)))
        if mission.revision != revision:
            revision = mission.revision
            guidance.configure(ChainConfig.from_message(mission.active_chain()))
            revisions.append((t, revision))
        samples = ReferenceBuffer()
        for sample in mission.samples(stage_stamps(k, step_ns, spec.time.integrator)):
            samples.add(sample.stamp_ns, sample.revision, sample.names, sample.positions, sample.velocities)
        outcome = guidance.step(t, dt, names, plant.positions, samples.reference())
        held += outcome.held
        plant.apply_reference(outcome.names, outcome.positions, dt)
        commanded = dict(zip(outcome.names, outcome.positions))
        reference[k + 1] = [commanded[n] for n in names]
        actual[k + 1] = plant.positions
    history = ClosedLoopHistory(names, np.arange(ticks + 1) * dt, actual, reference, error_m, error_rad,
                                linear, angular, revisions, held)
    return history, plant


def main(argv: Sequence[str] | None = None) -> None:
    """Run a scenario with the dynamic plant and print its task error, vehicle gap and saturation."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("scenario", help="scenario file")
    parser.add_argument("--plant", help="plant parameter file merged over the scenario's plant parameters")
    parser.add_argument("--current", type=float, nargs=3, metavar=("VX", "VY", "VZ"),
                        help="world-frame water current (m/s), ramped in over 2 s")
    parser.add_argument("--switching", choices=("smooth", "abrupt"), default="smooth")
    args = parser.parse_args(argv)
    overrides = read_plant_file(args.plant) if args.plant else {}
    if args.current:
        overrides = {**overrides, "environment": {**overrides.get("environment", {}),
                                                  "current": {"velocity": list(args.current), "ramp_time": 2.0}}}
    scenario = load_scenario(args.scenario)
    params = scenario_plant_parameters(scenario, overrides)
    history, plant = run_closed_loop(scenario, lambda built: DynamicPlant(built, params), args.switching)
    late = history.t[:-1] >= history.t[-1] - 0.25 * history.t[-1]
    print(f"task error max {history.max_task_error_m:.4g} m {history.max_task_error_rad:.4g} rad; "
          f"last quarter {history.task_error_m[late].max():.4g} m {history.task_error_rad[late].max():.4g} rad")
    print(f"vehicle gap |q_r - q_a| max {history.max_vehicle_gap_m:.4g} m {history.max_vehicle_gap_rad:.4g} rad")
    print(f"model changes at {[round(t, 2) for t, _ in history.revisions]} s; guidance holds {history.held_ticks}")
    saturation = ", ".join(f"{name} {seconds:.3f} s" for name, seconds in plant.saturation_times().items())
    print(f"thruster saturation: {saturation or 'none'}; "
          f"torque-limited joints (last step): {plant.torque_limited or 'none'}")


if __name__ == "__main__":
    main()
