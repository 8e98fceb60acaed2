"""Data of the operating-state model: conditions, system states, chain changes and the per-tick update."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Mapping

import numpy as np

from uvms_mission.operating_states.guards import Precedence
from uvms_mission.trajectories import TrajectoryGenerator, TrajectorySample


@dataclass(frozen=True)
class Condition:
    """One active reason for a system's state.

    ``held`` are the variables the condition keeps primary and ``generators``
    their references (a ramp, a lock's constant).
    """

    kind: Precedence
    name: str
    system: str
    state: str
    since: float
    reason: str
    held: Mapping[str, TrajectoryGenerator] = field(default_factory=dict)
    order: int = 0  # declaration order, the last tie-break of the precedence


@dataclass(frozen=True)
class SystemState:
    """Current operating state of one system, why, since when (s), and every condition holding."""

    system: str
    state: str
    reason: str
    since: float
    conditions: tuple[str, ...]


@dataclass(frozen=True)
class ChainChange:
    """A reconfiguration (thesis §4.3, Fig. 29): add or remove a sub-chain at a tick boundary.

    For ``add``: ``kind`` names the virtual chain type (``obstacle``, ``task``,
    ``grasp``) built by the caller, with its base/end link specs (``world``,
    ``<chain>``, ``<chain>:<k>``), ``mount`` (4×4, m and rad), the scenario
    names of its variables and those of them that are primary (with a hold at
    their closed value as generator). ``remove`` needs only ``chain``.
    """

    action: Literal["add", "remove"]
    chain: str
    reason: str
    kind: str = "obstacle"
    base: str = "world"
    end: str | None = None
    mount: np.ndarray | None = None
    variables: tuple[str, ...] = ()
    primary: tuple[str, ...] = ()


@dataclass(frozen=True)
class ModelUpdate:
    """What changed at one tick boundary, and the model now in force.

    Attributes:
        t: tick time, s.
        revision: incremented at every change of the model (state, partition, chains).
        changed: whether this tick changed the model.
        states: current state of every system.
        primary: primary variables (scenario column order, then added chains').
        weights: pseudo-inverse weights of secondary variables (Eq. 6.1; default 1).
        became_primary, became_secondary: the variables that changed role now.
        generators: references the changed variables need (ramps, lock constants),
            including held variables whose holder changed.
        current: state overrides for variables entering their generator: a locked
            joint is at rest at its lock value whatever it did before.
        entered: variables of ``generators`` that already start from the variable's
            state now (a smooth handover): the task uses them as they are.
        chain_changes: reconfigurations to apply before repartitioning.
        switched_systems: systems whose state changed now.
        planned_crossings: one line per new generator that reaches a protected value
            (empty when every plan stays clear).
    """

    t: float
    revision: int
    changed: bool
    states: Mapping[str, SystemState]
    primary: tuple[str, ...]
    weights: Mapping[str, float]
    became_primary: tuple[str, ...] = ()
    became_secondary: tuple[str, ...] = ()
    generators: Mapping[str, TrajectoryGenerator] = field(default_factory=dict)
    current: Mapping[str, TrajectorySample] = field(default_factory=dict)
    entered: tuple[str, ...] = ()
    chain_changes: tuple[ChainChange, ...] = ()
    switched_systems: tuple[str, ...] = ()
    planned_crossings: tuple[str, ...] = ()
