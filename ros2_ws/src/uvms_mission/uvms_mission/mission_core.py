"""What the mission publishes for a scenario, without ROS: the active chain, the states, q_d samples.

The partition is the scenario's ``primary`` list plus the primary variables of
each system's current operating state (:meth:`Scenario.partition`); the task
(:class:`~uvms_mission.task.Task`) gives the reference of every primary
variable. The mission decides the partition at tick boundaries only: a new
partition (issue 6, the hybrid state machine) is adopted with
:meth:`MissionPlan.set_states`, which increments the revision that the
latched active chain carries and guidance switches to at the next tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from uvms_guidance.lockstep import new_sample_stamps, seconds, step_nanoseconds, tick_count
from uvms_mission.scenario import Scenario, ScenarioError
from uvms_mission.scene_builder import BuiltScene
from uvms_mission.task import Task
from uvms_mission.trajectories import Sample

# Scenario state names → SystemOperatingState constants (uvms_msgs): STATIONARY .. COOPERATIVE.
STATE_CODES = {"stationary": 0, "mobile": 1, "joint_fault": 2, "avoiding": 3, "collision_avoidance": 3,
               "hold": 4, "cooperative": 5}


@dataclass(frozen=True)
class ActiveChainData:
    """The fields of ``uvms_msgs/ActiveChain`` for one partition (columns = scenario variables)."""

    revision: int
    scenario_name: str
    scenario_file: str
    screw_system_dimension: int
    variable_names: list[str]
    subchain_of_variable: list[str]
    subchain_names: list[str]
    active_subchains: list[str]
    circuit_count: int
    circuit_matrix: list[int]      # B, row-major l × F
    primary_mask: list[bool]
    weights: list[float]
    clik_gains: list[float]


@dataclass(frozen=True)
class TaskSample:
    """q_d and q̇_d of the primary variables at one stamp (ns)."""

    stamp_ns: int
    names: list[str]
    positions: list[float]
    velocities: list[float]


def state_code(file: str, system: str, state: str) -> int:
    """The message constant of a scenario state name; :class:`ScenarioError` for a name without one."""
    try:
        return STATE_CODES[state]
    except KeyError:
        raise ScenarioError(file, ("systems", system, "states", state),
                            f"state {state!r} has no operating-state constant (known: {sorted(STATE_CODES)})") from None


class MissionPlan:
    """The mission's model of one scenario: states, partition, task and revision."""

    def __init__(self, built: BuiltScene) -> None:
        self.built = built
        self.scenario: Scenario = built.scenario
        spec = self.scenario.spec
        self.step_ns = step_nanoseconds(spec.time.step)
        self.ticks = tick_count(spec.time.duration, spec.time.step)
        self.method = spec.time.integrator
        self.variables = built.variables
        self.states = self.scenario.initial_states()
        for system, state in self.states.items():
            state_code(self.scenario.file, system, state)
        self.revision = 1
        self.primary, self.weights = self.scenario.partition(self.states)
        self.task = Task(spec, built.positions(), self.primary)

    def set_states(self, states: Mapping[str, str], t: float, current: Mapping[str, Sample]) -> None:
        """Adopt new operating states at tick time ``t`` (s): new partition, task following it, revision + 1."""
        for system, state in states.items():
            state_code(self.scenario.file, system, state)
        self.states = dict(states)
        self.primary, self.weights = self.scenario.partition(self.states)
        self.task.set_primary(self.primary, t, current)
        self.revision += 1

    def active_chain(self) -> ActiveChainData:
        """The latched active chain of the current partition."""
        scene = self.built.scene
        chain_of = {v: c.name for c in self.scenario.chains for v in c.spec.variables}
        gains = self.scenario.spec.clik_gains
        primary = set(self.primary)
        return ActiveChainData(
            revision=self.revision,
            scenario_name=self.scenario.spec.name,
            scenario_file=self.scenario.file,
            screw_system_dimension=self.scenario.order,
            variable_names=list(self.variables),
            subchain_of_variable=[chain_of[v] for v in self.variables],
            subchain_names=[c.name for c in self.scenario.chains],
            active_subchains=list(scene.chain_names),
            circuit_count=scene.n_circuits,
            circuit_matrix=[int(b) for b in np.asarray(scene.circuit_matrix).ravel()],
            primary_mask=[v in primary for v in self.variables],
            weights=[float(self.weights.get(v, 1.0)) for v in self.variables],
            clik_gains=[float(gains.get(v, 0.0)) if v in primary else 0.0 for v in self.variables],
        )

    def samples_for_tick(self, k: int) -> list[TaskSample]:
        """The q_d samples to publish on the actual joints of tick k (none at or after the last tick)."""
        if k >= self.ticks:
            return []
        samples = []
        for stamp in new_sample_stamps(k, self.step_ns, self.method):
            reference = self.task.reference(seconds(stamp))
            samples.append(TaskSample(stamp, list(reference), [s.position for s in reference.values()],
                                      [s.velocity for s in reference.values()]))
        return samples
