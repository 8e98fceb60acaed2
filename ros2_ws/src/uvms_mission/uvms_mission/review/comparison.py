"""Comparison of two runs (:func:`compare`): KPI differences, an overlay plot and an HTML page."""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any, Sequence

import matplotlib.pyplot as plt
import numpy as np

from uvms_mission.review.data import ReviewError, Run, load_run, run_name
from uvms_mission.review.figures import LEGEND_LOCATION, PLOT_STYLE, save_figure, set_margins
from uvms_mission.review.kinematics import run_kinematics
from uvms_mission.review.kpis import Kpi, TaskErrors, compute_kpis, error_norm, format_value, task_errors
from uvms_mission.review.report import image_tag, write_html


def kpi_differences(first: Sequence[Kpi], second: Sequence[Kpi]) -> dict[str, dict[str, Any]]:
    """Per KPI: value of A, value of B and B − A (None when either is missing)."""
    by_name = {kpi.name: kpi for kpi in second}
    out = {}
    for a in first:
        b = by_name.get(a.name)
        b_value = b.value if b is not None else None
        difference = b_value - a.value if a.value is not None and b_value is not None else None
        out[a.name] = {"a": a.value, "b": b_value, "b_minus_a": difference, "unit": a.unit}
    return out


def _plot_compare(runs: Sequence[tuple[str, Run, TaskErrors | None]], path: Path) -> Path | None:
    """Task error norm and max |joint velocity| over sim time of both runs."""
    figure, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    drawn = False
    for (label, run, task), style in zip(runs, ("-", "--")):
        if task is not None:
            axes[0].plot(task.times, error_norm(task.errors), style, lw=0.9, label=label)
            drawn = True
        if run.joints is not None:
            speeds = np.nanmax(np.abs(run.joints.velocities), axis=1)
            axes[1].plot(run.joints.stamps, speeds, style, lw=0.9, label=label)
            drawn = True
        for switch in run.switches:
            axes[1].axvline(switch.time, ls=":", color="k", lw=0.8)
    if not drawn:
        plt.close(figure)
        return None
    axes[0].set_ylabel("task error norm [m or rad]")
    axes[1].set_ylabel("max |joint velocity|\n[m/s or rad/s]")
    axes[1].set_xlabel("sim time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=8, loc=LEGEND_LOCATION)
    axes[0].set_title("A (solid) vs B (dashed); dotted: state switches")
    set_margins(figure, top=0.4)
    return save_figure(figure, path)


def compare(first: str | Path, second: str | Path, output: str | Path,
            scenario: str | Path | None = None) -> tuple[Path, dict[str, dict[str, Any]]]:
    """Compare two bags: ``compare.json`` (KPIs and B − A), ``compare.png`` and ``compare.html``."""
    out = Path(output)
    runs, kpis = [], []
    for label, path in (("A", first), ("B", second)):
        run = load_run(path, scenario)
        kinematics = run_kinematics(run)
        runs.append((f"{label}: {run_name(run.bag)}", run, task_errors(run, kinematics)))
        kpis.append(compute_kpis(run, kinematics))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ReviewError(f"{out}: cannot create the output folder: {error.strerror}") from None
    differences = kpi_differences(kpis[0], kpis[1])
    document = {"a": str(runs[0][1].bag), "b": str(runs[1][1].bag), "kpis": differences}
    (out / "compare.json").write_text(json.dumps(document, indent=2), encoding="utf-8")
    rows = "".join(f"<tr><td>{html.escape(name)}</td><td>{format_value(d['a'])}</td><td>{format_value(d['b'])}</td>"
                   f"<td>{format_value(d['b_minus_a'])}</td><td>{html.escape(d['unit'])}</td></tr>"
                   for name, d in differences.items())
    table = f"<table><tr><th>KPI</th><th>A</th><th>B</th><th>B − A</th><th>unit</th></tr>{rows}</table>"
    with plt.rc_context(PLOT_STYLE):
        plot = _plot_compare(runs, out / "compare.png")
    warnings = "".join(f"<p><strong>warning ({label[0]}):</strong> {html.escape(w)}</p>"
                       for label, run, _task in runs for w in run.warnings)
    sections = [("Runs", f"<p>A: <code>{html.escape(document['a'])}</code><br>"
                         f"B: <code>{html.escape(document['b'])}</code></p>{warnings}"),
                ("KPI differences", table)]
    if plot is not None:
        sections.append(("Overlay", image_tag(plot, out, "task error and joint speed, A vs B")))
    write_html(out / "compare.html", "Run comparison", sections)
    return out, differences


def format_differences(differences: dict[str, dict[str, Any]]) -> str:
    """The KPI differences as a Markdown table."""
    lines = ["| KPI | A | B | B − A | unit |", "|---|---|---|---|---|"]
    lines += [f"| {name} | {format_value(d['a'])} | {format_value(d['b'])} "
              f"| {format_value(d['b_minus_a'])} | {d['unit']} |"
              for name, d in differences.items()]
    return "\n".join(lines)
