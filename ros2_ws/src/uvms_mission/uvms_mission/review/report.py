"""The review of one run (:func:`review`): KPI files, figures and a self-contained HTML report."""

from __future__ import annotations

import base64
import html
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import matplotlib.pyplot as plt

from uvms_mission.review.data import SUITE_TOPICS, ReviewError, Run, default_output, load_run, run_name
from uvms_mission.review.figures import PLOT_STYLE
from uvms_mission.review.foxglove import write_run_layout
from uvms_mission.review.kinematics import run_kinematics
from uvms_mission.review.kpis import Kpi, compute_kpis, format_value, kpi_table, task_errors
from uvms_mission.review.scene_plots import animate, plot_scene, plot_trajectories
from uvms_mission.review.time_plots import plot_guidance, plot_joints, plot_task


@dataclass
class Review:
    """What :func:`review` wrote."""

    output: Path
    kpis: list[Kpi]
    images: dict[str, Path] = field(default_factory=dict)   # caption → file
    report: Path | None = None
    kpi_json: Path | None = None
    layout: Path | None = None                               # Foxglove layout fitted to the run
    warnings: list[str] = field(default_factory=list)        # what makes the bag suspect


def kpis_json(run: Run, kpis: Sequence[Kpi]) -> dict[str, Any]:
    """The JSON document of a run's KPIs."""
    return {
        "bag": str(run.bag),
        "complete": run.complete,
        "scenario": run.built.scenario.file if run.built is not None else None,
        "topics": run.topic_counts,
        "not_recorded": [run.topic(t) for t in SUITE_TOPICS if not run.recorded(t)],
        "warnings": run.warnings,
        "kpis": {kpi.name: kpi.to_json() for kpi in kpis},
    }


def image_tag(path: Path, output: Path, caption: str) -> str:
    """An <img> embedding ``path`` as a data URI; ``data-file`` names the file it embeds."""
    kind = "gif" if path.suffix == ".gif" else "png"
    data = base64.b64encode(path.read_bytes()).decode()
    relative = path.relative_to(output).as_posix()
    return (f'<figure><img src="data:image/{kind};base64,{data}" data-file="{html.escape(relative)}" '
            f'alt="{html.escape(caption)}"><figcaption>{html.escape(caption)} '
            f'(<a href="{html.escape(relative)}">{html.escape(relative)}</a>)</figcaption></figure>')


def _kpi_html(kpis: Sequence[Kpi]) -> str:
    rows = "".join(f"<tr><td>{html.escape(k.name)}</td><td class='value'>{format_value(k.value)}</td>"
                   f"<td>{html.escape(k.unit)}</td>"
                   f"<td>{html.escape(k.description)}</td><td>{html.escape(k.note)}</td></tr>" for k in kpis)
    return f"<table><tr><th>KPI</th><th>value</th><th>unit</th><th>definition</th><th>note</th></tr>{rows}</table>"


STYLE = ("body{font-family:sans-serif;margin:2em;max-width:1300px}table{border-collapse:collapse}"
         "td,th{border:1px solid #ccc;padding:3px 8px;font-size:13px;text-align:left}"
         "td.value{white-space:nowrap;font-family:monospace}img{max-width:100%}figure{margin:1.5em 0}")


def write_html(path: Path, title: str, sections: Sequence[tuple[str, str]]) -> Path:
    """A self-contained HTML page of (heading, HTML body) sections."""
    body = "".join(f"<h2>{html.escape(heading)}</h2>{content}" for heading, content in sections)
    path.write_text(f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
                    f"<style>{STYLE}</style></head><body><h1>{html.escape(title)}</h1>{body}</body></html>",
                    encoding="utf-8")
    return path


def review(path: str | Path, output: str | Path | None = None, scenario: str | Path | None = None,
           animation: bool = True) -> Review:
    """Review one bag: KPIs (``kpis.json``, ``kpis.md``), PNG plots, scene picture, GIF, ``report.html`` and
    ``foxglove_layout.json`` (the shipped layout fitted to the run's topics and indices)."""
    run = load_run(path, scenario)
    out = Path(output) if output is not None else default_output(run.bag)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ReviewError(f"{out}: cannot create the output folder: {error.strerror}") from None
    kinematics = run_kinematics(run)
    task = task_errors(run, kinematics)
    kpis = compute_kpis(run, kinematics)
    result = Review(out, kpis, warnings=run.warnings)
    result.kpi_json = out / "kpis.json"
    result.kpi_json.write_text(json.dumps(kpis_json(run, kpis), indent=2), encoding="utf-8")
    (out / "kpis.md").write_text(kpi_table(kpis) + "\n", encoding="utf-8")
    result.layout = write_run_layout(run, out / "foxglove_layout.json")
    makers: list[tuple[str, Callable[[Path], Path | None], str]] = [
        ("task variables and errors", lambda p: plot_task(run, task, p), "task.png"),
        ("joint positions and velocities", lambda p: plot_joints(run, p), "joints.png"),
        ("paths", lambda p: plot_trajectories(run, kinematics, p), "trajectories.png"),
        ("scene at several instants", lambda p: plot_scene(run, kinematics, p), "scene.png"),
        ("guidance status", lambda p: plot_guidance(run, p), "guidance.png"),
    ]
    if animation:
        makers.append(("animation of the run", lambda p: animate(run, kinematics, p), "animation.gif"))
    with plt.rc_context(PLOT_STYLE):
        for caption, make, name in makers:
            written = make(out / name)
            if written is not None:
                result.images[caption] = written
    figures = "".join(image_tag(p, out, caption) for caption, p in result.images.items())
    result.report = write_html(out / "report.html", f"Run review: {run_name(run.bag)}",
                               [("Run", _run_html(run)), ("KPIs", _kpi_html(kpis)), ("Figures", figures)])
    return result


def run_summary(run: Run) -> dict[str, Any] | None:
    """The main job's ``summary.json`` of this bag's run folder (None for a bag recorded otherwise).

    Only a summary that names this bag counts: a folder may hold a summary of another run.
    """
    path = default_output(run.bag).parent / "summary.json"
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    named = Path(str(summary.get("bag", ""))) if isinstance(summary, dict) else None
    return summary if named is not None and named.name and named.resolve() == run.bag.resolve() else None


def _run_html(run: Run) -> str:
    """The report's "Run" section: scenario, outcome and timing of the main job, bag and topics."""
    built = run.built
    parts = []
    if built is not None:
        spec = built.scenario.spec
        parts.append(f"<p>scenario <strong>{html.escape(spec.name)}</strong> "
                     f"(<code>{html.escape(built.scenario.file)}</code>)</p>")
        if spec.description:
            parts.append(f"<p>{html.escape(spec.description.strip())}</p>")
    else:
        parts.append("<p>scenario unknown (no scene pictures)</p>")
    summary = run_summary(run)
    if summary is not None:
        published = sum(summary.get("published_counts", {}).values())
        lost = summary.get("messages_lost") or {}
        parts.append(
            f"<p>outcome: <strong>{html.escape(str(summary.get('outcome')))}</strong>; "
            f"{summary.get('ticks')} ticks, {summary.get('held_ticks')} held; wall time "
            f"{_seconds(summary.get('wall_time'))} stepping, {_seconds(summary.get('total_wall_time'))} in all; "
            f"real-time factor {_number(summary.get('real_time_factor'), '.1f')}</p>"
            f"<p>publisher counts of {html.escape(', '.join(summary.get('counted_nodes', [])) or 'no node')}: "
            f"{published} published, lost in the bag: "
            f"{html.escape(', '.join(f'{t} {n}' for t, n in sorted(lost.items())) or 'none')}</p>")
    else:
        parts.append("<p>no summary of the main job next to this bag (outcome and timing unknown)</p>")
    missing = [run.topic(t) for t in SUITE_TOPICS if not run.recorded(t)]
    recorded = (f"not recorded: {html.escape(', '.join(missing))}" if missing
                else f"all {len(SUITE_TOPICS)} suite topics recorded")
    parts.append(f"<p>bag <code>{html.escape(str(run.bag))}</code> ({'complete' if run.complete else 'truncated'}), "
                 f"{sum(run.topic_counts.values())} messages; {recorded}</p>")
    parts += [f"<p><strong>warning:</strong> {html.escape(w)}</p>" for w in run.warnings]
    parts.append('<p>Foxglove: Layouts → Import <a href="foxglove_layout.json">foxglove_layout.json</a> '
                 "(this run's topics and indices), then open the bag's MCAP file</p>")
    return "".join(parts)


def _number(value: Any, spec: str) -> str:
    """``value`` formatted by ``spec``, or "–" when it is not a number."""
    return format(value, spec) if isinstance(value, (int, float)) else "–"


def _seconds(value: Any) -> str:
    """``value`` in seconds with two decimals, or "– s"."""
    return f"{_number(value, '.2f')} s"
