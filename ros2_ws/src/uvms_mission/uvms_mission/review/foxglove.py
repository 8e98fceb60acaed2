"""A Foxglove layout fitted to one run: the shipped layout with the run's topics, indices and names.

Foxglove picks array entries by index, and the shipped layout
(``uvms_mission/config/foxglove_layout.json``) can only assume the default
scenario's order. The review rewrites it for the bag it reads:

- every topic in the run's namespace (``/rov1/uvms/joint_states`` for a run
  in ``/rov1``), those the 3D panel shows too;
- the task panel on the task chain's variables at their index in the first
  recorded ``task_reference`` (the initial partition: after a
  repartitioning the primaries, and so the indices, may change);
- joint panels labelled with the joint names at those indices.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from uvms_mission.review.data import JointSeries, Run
from uvms_ros.topics import JOINT_STATES, REFERENCE_JOINT_STATES, TASK_REFERENCE

SHIPPED_LAYOUT = Path("config") / "foxglove_layout.json"   # in uvms_mission's share folder
SOURCE_LAYOUT = Path(__file__).resolve().parents[2] / SHIPPED_LAYOUT  # the same file in a source checkout
TASK_PANEL = "Plot!task"
JOINT_PANELS = {"Plot!positions": "position", "Plot!velocities": "velocity"}


def shipped_layout() -> dict[str, Any]:
    """The layout uvms_mission installs (its source copy when the package is not installed)."""
    try:
        path = Path(get_package_share_directory("uvms_mission")) / SHIPPED_LAYOUT
    except PackageNotFoundError:
        path = SOURCE_LAYOUT
    return json.loads(path.read_text(encoding="utf-8"))


def first_message_names(series: JointSeries) -> list[str]:
    """The names of a series' first message, in its order (the series' first columns with a value there)."""
    return [name for k, name in enumerate(series.names) if not np.isnan(series.positions[0, k])]


def _path(value: str, label: str) -> dict[str, Any]:
    return {"value": value, "enabled": True, "timestampMethod": "headerStamp", "label": label}


def _task_variables(run: Run) -> list[str]:
    """Variables of the scene's task chain (role task), in chain order; none without a scene."""
    built = run.built
    if built is None:
        return []
    return [variable for chain in built.scenario.chains if built.scene.chain(chain.name).role.value == "task"
            for variable in chain.spec.variables]


def run_layout(run: Run, template: dict[str, Any] | None = None) -> dict[str, Any]:
    """``template`` (default: the shipped layout) fitted to ``run``'s namespace, indices and names."""
    layout = copy.deepcopy(template if template is not None else shipped_layout())
    panels = layout["configById"]
    for panel in panels.values():
        for entry in panel.get("paths", []):
            topic, dot, field = entry["value"].partition(".")
            entry["value"] = run.topic(topic) + dot + field
        for key in ("topicPath", "topicToRender"):
            if key in panel:
                panel[key] = run.topic(panel[key])
        if "topics" in panel:   # the 3D panel's topics and their display settings
            panel["topics"] = {run.topic(topic): settings for topic, settings in panel["topics"].items()}
    desired = run.series.get(TASK_REFERENCE)
    task = _task_variables(run)
    if TASK_PANEL in panels and desired is not None and task:
        order = first_message_names(desired)
        shown = [name for name in task if name in order]
        status_paths = [p for p in panels[TASK_PANEL]["paths"] if not p["value"].startswith(run.topic(TASK_REFERENCE))]
        panels[TASK_PANEL]["paths"] = [_path(f"{run.topic(TASK_REFERENCE)}.position[{order.index(name)}]",
                                             f"desired {name}") for name in shown] + status_paths
        panels[TASK_PANEL]["title"] = f"Desired task {', '.join(shown)} and guidance task error"
    for name, field in JOINT_PANELS.items():
        for entry in panels.get(name, {}).get("paths", []):
            _label_joint(run, entry, field)
    return layout


def _label_joint(run: Run, entry: dict[str, Any], field: str) -> None:
    """Label a ``<joint topic>.<field>[k]`` path with the joint name at index k of that topic's first message."""
    for topic, kind in ((JOINT_STATES, "actual"), (REFERENCE_JOINT_STATES, "reference")):
        prefix = f"{run.topic(topic)}.{field}["
        series = run.series.get(topic)
        if entry["value"].startswith(prefix) and series is not None:
            index = int(entry["value"][len(prefix):].rstrip("]"))
            names = first_message_names(series)
            if index < len(names):
                entry["label"] = f"{kind} {names[index]}"


def write_run_layout(run: Run, path: Path) -> Path:
    """Write :func:`run_layout` of ``run`` to ``path`` (JSON, for Foxglove's Layouts → Import)."""
    path.write_text(json.dumps(run_layout(run), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return path
