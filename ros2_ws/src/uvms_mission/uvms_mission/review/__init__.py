"""Review of a recorded run: arrays, KPIs, plots, scene pictures, animation and an HTML report.

:func:`review` writes everything into one output folder; :func:`compare`
writes the KPI differences of two runs. The modules, in the order a review
uses them:

- :mod:`.data`: :func:`load_run` reads a bag into a :class:`Run` (the suite
  topics as arrays over sim time, the scenario's scene when known);
- :mod:`.kinematics`: :func:`run_kinematics` runs the recorded joints through
  the scene's position kinematics (actual task values by closure, Eq. 7.3);
- :mod:`.kpis`: :func:`compute_kpis`, every :class:`Kpi` of a run;
- :mod:`.figures`: style, margins and saving shared by every figure;
- :mod:`.time_plots`: task variables, joint states and guidance status over sim time;
- :mod:`.scene_plots`: paths, the scene at several instants and the animation;
- :mod:`.report`: :func:`review` and its HTML report;
- :mod:`.comparison`: :func:`compare` of two runs.

Importing the package selects matplotlib's Agg backend (files only, no display)
before any of its modules imports pyplot.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from uvms_mission.review.comparison import compare, format_differences, kpi_differences  # noqa: E402
from uvms_mission.review.data import (  # noqa: E402
    JointSeries,
    ReviewError,
    Run,
    Switch,
    default_output,
    load_run,
    open_scenario,
    resolve_bag,
    run_name,
)
from uvms_mission.review.kinematics import (  # noqa: E402
    Kinematics,
    reference_series,
    run_kinematics,
)
from uvms_mission.review.kpis import (  # noqa: E402
    Kpi,
    TaskErrors,
    compute_kpis,
    format_value,
    kpi_table,
    task_errors,
    vehicle_motion,
    velocity_jump,
)
from uvms_mission.review.report import Review, kpis_json, review, write_html  # noqa: E402
from uvms_mission.review.scene_plots import animate, desired_task_path, plot_scene, plot_trajectories  # noqa: E402
from uvms_mission.review.time_plots import plot_guidance, plot_joints, plot_task, si_scale, variable_groups  # noqa: E402

__all__ = [
    "JointSeries",
    "Kinematics",
    "Kpi",
    "Review",
    "ReviewError",
    "Run",
    "Switch",
    "TaskErrors",
    "animate",
    "compare",
    "compute_kpis",
    "default_output",
    "desired_task_path",
    "format_differences",
    "format_value",
    "kpi_differences",
    "kpi_table",
    "kpis_json",
    "load_run",
    "open_scenario",
    "plot_guidance",
    "plot_joints",
    "plot_scene",
    "plot_task",
    "plot_trajectories",
    "reference_series",
    "resolve_bag",
    "review",
    "run_kinematics",
    "run_name",
    "si_scale",
    "task_errors",
    "variable_groups",
    "vehicle_motion",
    "velocity_jump",
    "write_html",
]
