"""Guidance of a scenario configured as the mission would configure it, without DDS."""

from __future__ import annotations

from pathlib import Path

from uvms_core.guidance_core import ChainConfig, GuidanceCore
from uvms_core.scene_builder import load_and_build
from uvms_mission.mission_core import MissionSupervisor


def configured_guidance(scenario: str | Path) -> tuple[GuidanceCore, MissionSupervisor]:
    """A :class:`GuidanceCore` on its own scene, configured with the first active chain of the
    :class:`MissionSupervisor` (on another scene) of ``scenario``, as the two nodes are."""
    built = load_and_build(str(scenario))
    plan = MissionSupervisor(built.scenario, built=built)
    built = load_and_build(str(scenario))
    core = GuidanceCore.from_built(built)
    chain = plan.active_chain()
    core.configure(ChainConfig.from_columns(chain.revision, chain.variable_names, chain.primary_mask,
                                            chain.weights, chain.clik_gains))
    return core, plan
