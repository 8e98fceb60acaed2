"""Scenario variants of the §7.1.2b hybrid scene with another elbow guard (YAML text)."""

from __future__ import annotations

from pathlib import Path

from uvms_core.scenario import resolve_scenario_file

HYBRID = resolve_scenario_file("package://uvms_core/scenarios/7.1.2b-hybrid.yaml")


def elbow_guard_variant(*, enter: float = 0.1, leave: float = 0.71, target: float = 0.78, ramp_time: float = 1.0,
                        protect: float | None = None, acceleration: float | None = None,
                        name: str = "q_m2_near_singularity", base: Path = HYBRID, head: str = "") -> str:
    """``base`` with its one event replaced: q_m2 guarded below ``enter`` / above ``leave``, ramped to
    ``target`` in ``ramp_time`` s, optionally ``protect``-ed above a value and with a handover bound;
    ``head`` adds top-level keys (e.g. a shorter ``time``, another ``task``)."""
    lines = [f"extends: {base}", head.rstrip("\n"), "events:", f"  - name: {name}", "    system: uvms1",
             "    state: mobile", f"    enter: {{variable: q_m2, below: {enter}}}",
             f"    leave: {{variable: q_m2, above: {leave}}}",
             f"    ramp: {{variable: q_m2, target: {target}, duration: {ramp_time}}}"]
    if protect is not None:
        lines.append(f"    protect: {{above: {protect}}}")
    if acceleration is not None:
        lines.append(f"    handover: {{max_acceleration: {acceleration}}}")
    return "\n".join(line for line in lines if line) + "\n"
