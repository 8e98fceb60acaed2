"""Cross-reference checks of a scenario: every chain, link, variable, system and state a name
refers to must exist, and names must be unique."""

from __future__ import annotations

import re
from typing import Iterable

from .base import WORLD
from .errors import KeyPath, _Problem
from .schema import ScenarioSpec


def _link_chain(link: str) -> str:
    """Chain named by a link spec ``world`` | ``<chain>`` | ``<chain>:<k>``."""
    return link.partition(":")[0]


def _check_link(link: str, known_chains: Iterable[str], key_path: KeyPath) -> None:
    chain, sep, index = link.partition(":")
    if link != WORLD and chain not in known_chains:
        raise _Problem(key_path, f"link {link!r} names no earlier chain (known: {sorted(known_chains)}, or 'world')")
    if sep and not re.fullmatch(r"\d+", index):
        raise _Problem(key_path, f"link index in {link!r} must be a non-negative integer")


def _check_references(spec: ScenarioSpec) -> None:
    """Every name a scenario uses must exist, once."""
    chains: list[str] = []
    variables: dict[str, str] = {}
    for i, chain in enumerate(spec.chains):
        if chain.name in chains or chain.name == WORLD:
            raise _Problem(("chains", i, "name"), f"duplicate chain name {chain.name!r}")
        _check_link(chain.base, chains, ("chains", i, "base"))
        if chain.end is not None:
            _check_link(chain.end, chains, ("chains", i, "end"))
        for j, variable in enumerate(chain.variables):
            if variable in variables:
                raise _Problem(("chains", i, "variables", j),
                               f"variable {variable!r} already belongs to chain {variables[variable]!r}")
            variables[variable] = chain.name
        chains.append(chain.name)

    def known_variable(name: str, key_path: KeyPath) -> None:
        if name not in variables:
            raise _Problem(key_path, f"unknown variable {name!r} (not a variable of any chain)")

    def known_state(system: str, state: str, key_path: KeyPath) -> None:
        if system not in spec.systems:
            raise _Problem(key_path[:-1] + ("system",), f"unknown system {system!r} (systems: {sorted(spec.systems)})")
        if state not in spec.systems[system].states:
            raise _Problem(key_path, f"unknown operating state {state!r} of {system} "
                           f"(states: {sorted(spec.systems[system].states)})")

    def has_generator(names: list[str], key_path: KeyPath) -> None:
        missing = [v for v in names if v not in spec.task and not _held_by_event(spec, v)]
        if missing:
            raise _Problem(key_path, f"primary variables without a task generator: {missing}")

    for variable in spec.task:
        known_variable(variable, ("task", variable))
    for k, variable in enumerate(spec.primary):
        known_variable(variable, ("primary", k))
    has_generator(spec.primary, ("primary",))
    for system, members in spec.systems.items():
        for key, name in [("vehicle", members.vehicle), *(("arms", arm) for arm in members.arms)]:
            if name not in chains:
                raise _Problem(("systems", system, key), f"unknown chain {name!r}")
        own = {v for chain in spec.chains if chain.name in (members.vehicle, *members.arms) for v in chain.variables}
        for state, partition in members.states.items():
            where = ("systems", system, "states", state)
            for k, variable in enumerate(partition.primary):
                known_variable(variable, (*where, "primary", k))
                if variable not in own:
                    raise _Problem((*where, "primary", k), f"{variable!r} is not a variable of {system}'s chains")
            if len(set(partition.primary)) != len(partition.primary):
                raise _Problem((*where, "primary"), "a variable is listed twice")
            for variable in partition.weights:
                known_variable(variable, (*where, "weights", variable))
                if variable in partition.primary or variable in spec.primary:
                    raise _Problem((*where, "weights", variable),
                                   f"{variable!r} is primary in this state; weights apply to secondary variables")
            has_generator(partition.primary, (*where, "primary"))
        known_state(system, members.initial_state, ("systems", system, "initial_state"))
    joining = {v for join in spec.joins for v in join.grasp.variables}  # grasp chains added at run time
    for variable in spec.clik_gains:
        if variable not in joining:
            known_variable(variable, ("clik_gains", variable))
    arms = {arm for members in spec.systems.values() for arm in members.arms}
    for i, event in enumerate(spec.events):
        known_state(event.system, event.state, ("events", i, "state"))
        if event.enter.variable is not None:
            known_variable(event.enter.variable, ("events", i, "enter", "variable"))
        elif event.enter.measure == "limit_margin":
            known_variable(str(event.enter.of), ("events", i, "enter", "of"))
        elif event.enter.of not in chains or event.enter.of not in arms:
            raise _Problem(("events", i, "enter", "of"),
                           f"{event.enter.measure} is a measure of an arm chain; {event.enter.of!r} is not one "
                           f"(arms: {sorted(arms)})")
        if event.ramp is not None:
            known_variable(event.ramp.variable, ("events", i, "ramp", "variable"))
    for i, fault in enumerate(spec.faults):
        known_variable(fault.lock, ("faults", i, "lock"))
        known_state(fault.system, fault.state, ("faults", i, "state"))
        if fault.at > spec.time.duration:
            raise _Problem(("faults", i, "at"),
                           f"fault at {fault.at} s is after the end of the run ({spec.time.duration} s)")
    for i, obstacle in enumerate(spec.obstacles):
        _check_link(obstacle.link, chains, ("obstacles", i, "link"))
        known_state(obstacle.system, obstacle.state, ("obstacles", i, "state"))
        if obstacle.chain:
            order = 3 if spec.screw_system == "planar" else 6
            clash = sorted(set(obstacle.chain_variables(order)) & set(variables))
            if obstacle.chain_name in chains or clash:
                raise _Problem(("obstacles", i, "name"), f"obstacle chain {obstacle.chain_name!r} or its variables "
                               f"{clash or list(obstacle.chain_variables(order))} clash with the scenario's chains")


    order = 3 if spec.screw_system == "planar" else 6
    added = set()
    for i, join in enumerate(spec.joins):
        known_state(join.system, join.state, ("joins", i, "state"))
        for key in ("base", "end"):
            _check_link(getattr(join.grasp, key), chains, ("joins", i, "grasp", key))
        if join.grasp.name in chains or join.grasp.name in added:
            raise _Problem(("joins", i, "grasp", "name"), f"chain name {join.grasp.name!r} is already used")
        if len(join.grasp.variables) != order:
            raise _Problem(("joins", i, "grasp", "variables"), f"a grasp chain has {order} joints in a "
                           f"{spec.screw_system} scene, got {len(join.grasp.variables)} names")
        clash = sorted(set(join.grasp.variables) & set(variables))
        if clash:
            raise _Problem(("joins", i, "grasp", "variables"), f"variables {clash} already belong to chains")
        for key, when in (("at", join.at), ("leave_at", join.leave_at)):
            if when is not None and when > spec.time.duration:
                raise _Problem(("joins", i, key),
                               f"{key} {when} s is after the end of the run ({spec.time.duration} s)")
        added.add(join.grasp.name)


def _held_by_event(spec: ScenarioSpec, variable: str) -> bool:
    """Variables an event ramps or a fault locks get their generator from that event."""
    return any(e.ramp is not None and e.ramp.variable == variable for e in spec.events) or any(
        f.lock == variable for f in spec.faults
    )
