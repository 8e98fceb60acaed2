"""Plots over sim time: task variables and errors, joint states, guidance status.

Operating-state episodes are shaded lightly and switches dotted in every panel;
small values are drawn in milli, micro or nano units so that tick labels stay
plain numbers, and a panel whose values all stay below :data:`ROUND_OFF` says
so in words instead of drawing floating-point round-off as if it were signal;
one whose values differ by less than that is drawn as the constant it is.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from uvms_core.messages import FLAG_HOLD
from uvms_core.scene_geometry import chain_roles, virtual_variables
from uvms_mission.review.data import Run
from uvms_mission.review.figures import LEGEND_LOCATION, ROW_LEGEND_WIDTH, save_figure, set_margins
from uvms_mission.review.kinematics import reference_series
from uvms_mission.review.kpis import TaskErrors, finite_max

LOG_SCALE_SPAN = 100.0        # a status series spanning more than this ratio (two decades) is plotted on a log scale
SMALL_VALUES = 1e-2           # a panel whose |values| stay under this (m, rad) is drawn in milli/micro/nano units
SI_PREFIXES = ((1e-3, "m"), (1e-6, "µ"), (1e-9, "n"))
ROUND_OFF = 1e-9              # |values| (m, rad, m/s, rad/s) all under this: round-off, not drawn
STATE_BAND_ALPHA = 0.15       # opacity of the operating-state shading (light: the data stays in front)
VEHICLE_VARIABLE_MEANING = {"x": "x", "y": "y", "z": "z", "psi": "yaw ψ", "theta": "pitch θ",
                            "phi": "roll φ"}   # local variables of the vehicle chains (SNAME, §3.1)


def variable_groups(run: Run, names: Sequence[str]) -> list[tuple[str, list[str], str]]:
    """(title, variables, unit) groups for plotting: by sub-chain (titled with its role) and unit when known."""
    built = run.built
    unit_of: dict[str, str] = {}
    chain_of: dict[str, str] = dict(run.subchain_of)
    title_of: dict[str, str] = {}
    if built is not None:
        revolute = dict(zip(built.scene.variables, built.scene.revolute_mask.tolist()))
        roles = chain_roles(built)
        for name in names:
            if name in built.scene_name:
                unit_of[name] = "rad" if revolute[built.scene_name[name]] else "m"
                chain_of[name] = built.scene_name[name].split(".")[0]
                title_of[chain_of[name]] = f"{roles[chain_of[name]]} {chain_of[name]}"
    groups: dict[tuple[str, str], list[str]] = {}
    for name in names:
        key = (chain_of.get(name, name), unit_of.get(name, "m or rad"))
        groups.setdefault(key, []).append(name)
    return [(title_of.get(chain, chain), members, unit) for (chain, unit), members in groups.items()]


def variable_label(run: Run, name: str) -> str:
    """``name`` as a legend shows it: a vehicle variable with its meaning (``q_v3 (yaw ψ)``)."""
    built = run.built
    if built is None or name not in built.scene_name:
        return name
    chain, _, local = built.scene_name[name].partition(".")
    if built.scene.chain(chain).role.value != "vehicle" or local not in VEHICLE_VARIABLE_MEANING:
        return name
    return f"{name} ({VEHICLE_VARIABLE_MEANING[local]})"


def mark_round_off(ax: Axes, values: np.ndarray) -> bool:
    """Write "below 1e-09 throughout" on ``ax`` when every finite |value| is under :data:`ROUND_OFF`.

    Returns True when it did (the caller then draws no lines: they would show only round-off).
    """
    largest = finite_max(np.abs(values))
    if largest is None or largest >= ROUND_OFF:
        return False
    text = "0" if largest == 0 else f"below {ROUND_OFF:g} (round-off, max {largest:.1g})"
    text += " wherever recorded" if np.isnan(values).any() else " throughout"
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.35", fontsize=9)
    ax.set_yticks([])
    return True


def flatten_round_off(ax: Axes, values: np.ndarray) -> bool:
    """Give ``ax`` the y range of a constant when its finite values differ by less than :data:`ROUND_OFF`.

    Matplotlib would otherwise zoom into the spread, and a variable that is 0 or 3.14159... up to the last
    bits would be drawn as noise at the scale of 1e-15. The range is the value ± 5 % of its size (at least
    ± 0.05). Returns True when it set one.
    """
    finite = values[np.isfinite(values)]
    if not finite.size or np.ptp(finite) >= ROUND_OFF:
        return False
    centre = float(np.mean(finite))
    half = 0.05 * max(abs(centre), 1.0)
    ax.set_ylim(centre - half, centre + half)
    return True


def _shade_states(axes: Axes, run: Run, end: float) -> None:
    """Shade operating-state episodes and mark switches with vertical lines."""
    if not run.state_labels:
        return
    labels = [", ".join(f"{s}:{st}" for s, st in sorted(label.items())) for label in run.state_labels]
    palette = {}
    for k, label in enumerate(labels):
        palette.setdefault(label, plt.cm.Pastel1(len(palette) % 9))
        stop = run.state_times[k + 1] if k + 1 < len(labels) else end
        axes.axvspan(run.state_times[k], stop, color=palette[label], alpha=STATE_BAND_ALPHA, lw=0)
    for switch in run.switches:
        axes.axvline(switch.time, color="k", ls=":", lw=1)


def _state_legend(figure: Figure, run: Run) -> None:
    if not run.state_labels:
        return
    labels = list(dict.fromkeys(", ".join(f"{s}:{st}" for s, st in sorted(states.items()))
                                  for states in run.state_labels))
    handles = [plt.Rectangle((0, 0), 1, 1, color=plt.cm.Pastel1(k % 9), alpha=2 * STATE_BAND_ALPHA)
               for k in range(len(labels))]
    handles.append(plt.Line2D([], [], color="k", ls=":"))
    figure.legend(handles, labels + ["state switch"], loc="upper center", ncol=min(4, len(labels) + 1),
                  fontsize=8, frameon=False)


def si_scale(values: np.ndarray, unit: str) -> tuple[float, str]:
    """(factor, unit) that make small values readable: ``values / factor`` in mm, µm, nm (mrad, ...).

    Applies to units "m", "rad", "m or rad" and their rates ("m/s", ...) when the largest |value| lies
    between 1 nm (nrad) and SMALL_VALUES; otherwise (1, ``unit``): smaller values are round-off and read
    best as such (the axis shows its ×1e-16 multiplier).
    """
    parts = unit.split(" or ")
    if any(part.split("/")[0] not in ("m", "rad") for part in parts):
        return 1.0, unit
    largest = finite_max(np.abs(values))
    if largest is None or not SI_PREFIXES[-1][0] <= largest < SMALL_VALUES:
        return 1.0, unit
    factor, prefix = next((f, p) for f, p in SI_PREFIXES if largest >= f)
    return factor, " or ".join(prefix + part for part in parts)


def _row_legend(ax: Axes, handles: list[Any], labels: list[str]) -> None:
    """The legend of one row of a time-series figure, right of its last panel (never over the data)."""
    ax.legend(handles, labels, fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False,
              ncol=2 if len(labels) > 8 else 1)


def plot_task(run: Run, task: TaskErrors | None, path: Path) -> Path | None:
    """Desired vs actual task variables (left) and their errors (right) over sim time, one row per
    sub-chain and unit (small values in mm, µm, ... so that tick labels stay plain numbers)."""
    if task is None or not task.names:
        return None
    groups = variable_groups(run, task.names)
    figure, axes = plt.subplots(len(groups), 2, figsize=(12 + ROW_LEGEND_WIDTH, 2.4 * len(groups) + 0.8),
                                squeeze=False, sharex=True)
    for row, (title, members, unit) in enumerate(groups):
        columns = [task.names.index(name) for name in members]
        left, right = axes[row]
        scale, scaled_unit = si_scale(np.concatenate([task.desired[:, columns], task.actual[:, columns]]), unit)
        error_scale, error_unit = si_scale(task.errors[:, columns], unit)
        measured = [column for name, column in zip(members, columns) if name not in task.unmeasured]
        errors_shown = bool(measured) and not mark_round_off(right, task.errors[:, measured])
        handles, labels = [], []
        for name, column in zip(members, columns):
            line, = left.plot(task.times, task.desired[:, column] / scale, "--", lw=1.2)
            handles.append(line)
            if name in task.unmeasured:
                labels.append(f"{variable_label(run, name)} (q_a not measured)")
                continue
            labels.append(variable_label(run, name))
            left.plot(task.times, task.actual[:, column] / scale, color=line.get_color(), lw=0.9)
            if errors_shown:
                right.plot(task.times, task.errors[:, column] / error_scale, color=line.get_color(), lw=0.9)
        handles += [plt.Line2D([], [], color="0.3", ls="--"), plt.Line2D([], [], color="0.3")]
        labels += ["desired q_d", "actual q_a"]
        measured_columns = [column for name, column in zip(members, columns) if name not in task.unmeasured]
        shown = np.concatenate([task.desired[:, columns].ravel(), task.actual[:, measured_columns].ravel()])
        flatten_round_off(left, shown / scale)
        left.set_ylabel(f"{title} [{scaled_unit}]")
        right.set_ylabel(f"{title} error [{error_unit}]")
        if not measured:
            right.text(0.5, 0.5, "not measured (imposed)", ha="center", va="center", transform=right.transAxes,
                       color="0.4")
        _row_legend(right, handles, labels)
        for ax in (left, right):
            _shade_states(ax, run, float(task.times[-1]))
            ax.grid(alpha=0.3)
    axes[0, 0].set_title("task variables: desired q_d (dashed) and actual q_a (solid)")
    axes[0, 1].set_title("task error q_d − q_a")
    return _finish_time_figure(figure, axes, run, path)


def _finish_time_figure(figure: Any, axes: Any, run: Run, path: Path) -> Path:
    """Label the bottom row's time axes, add the state legend and margins, and save."""
    for ax in axes[-1]:
        ax.set_xlabel("sim time [s]")
    _state_legend(figure, run)
    set_margins(figure, right=ROW_LEGEND_WIDTH)
    return save_figure(figure, path)


def plot_joints(run: Run, path: Path) -> Path | None:
    """Every hardware joint's position and velocity, reference q_r (dashed, at the instant it is for) and
    actual, with the operating-state episodes shaded and the switches dotted."""
    joints = run.joints
    if joints is None:
        return None
    reference = reference_series(run)
    built = run.built
    names = joints.names
    if built is not None:
        virtual = virtual_variables(built)
        names = [n for n in names if n not in virtual]
    if not names:
        return None
    groups = variable_groups(run, names)
    figure, axes = plt.subplots(len(groups), 2, figsize=(12 + ROW_LEGEND_WIDTH, 2.3 * len(groups) + 0.8),
                                squeeze=False, sharex=True)
    end = float(joints.stamps[-1])
    for row, (title, members, unit) in enumerate(groups):
        columns = [joints.column(name) for name in members]
        colours = [f"C{k % 10}" for k in range(len(members))]
        for column, (attribute, axis_unit) in enumerate((("positions", unit), ("velocities", f"{unit}/s"))):
            ax = axes[row, column]
            actual = getattr(joints, attribute)[:, columns]
            referenced = [(name, colour) for name, colour in zip(members, colours)
                          if reference is not None and name in reference.names]
            planned = (getattr(reference, attribute)[:, [reference.column(name) for name, _ in referenced]]
                       if reference is not None and referenced else np.zeros((0, 0)))
            scale, scaled_unit = si_scale(actual, axis_unit)
            if not mark_round_off(ax, np.concatenate([actual.ravel(), planned.ravel()])):
                for k, colour in enumerate(colours):
                    ax.plot(joints.stamps, actual[:, k] / scale, lw=0.9, color=colour)
                for k, (_, colour) in enumerate(referenced):
                    ax.plot(reference.stamps, planned[:, k] / scale, "--", color=colour, lw=1.2, alpha=0.8)
                flatten_round_off(ax, np.concatenate([actual.ravel(), planned.ravel()]) / scale)
            ax.set_ylabel(f"{title} [{scaled_unit}]")
            ax.grid(alpha=0.3)
            _shade_states(ax, run, end)
        handles: list[Any] = [plt.Line2D([], [], color=colour) for colour in colours]
        labels = [variable_label(run, name) for name in members]
        if reference is not None:
            handles += [plt.Line2D([], [], color="0.3", ls="--"), plt.Line2D([], [], color="0.3")]
            labels += ["reference q_r", "actual"]
        _row_legend(axes[row, 1], handles, labels)
    reference_note = " (solid: actual, dashed: reference)" if reference is not None else " (reference not recorded)"
    axes[0, 0].set_title("joint positions" + reference_note)
    axes[0, 1].set_title("joint velocities" + reference_note)
    return _finish_time_figure(figure, axes, run, path)


def plot_guidance(run: Run, path: Path) -> Path | None:
    """Guidance solve time, condition number, closure residual and task error over sim time (held ticks marked)."""
    status = run.status
    panels = [(name, label, unit) for name, label, unit in (
        ("solve_time", "solve time\n(wall clock)", "ms"), ("condition_number", "condition number of N_s", ""),
        ("closure_residual", "closure residual", "m or rad"), ("task_error", "task error", "m or rad"))
        if name in status]
    if not panels:
        return None
    held = (status["flags"].astype(np.int64) & FLAG_HOLD) != 0 if "flags" in status else np.zeros(0, dtype=bool)
    figure, axes = plt.subplots(len(panels), 1, figsize=(10, 2.2 * len(panels) + 0.6), sharex=True, squeeze=False)
    for ax, (name, label, unit) in zip(axes[:, 0], panels):
        values = status[name] * (1e3 if name == "solve_time" else 1.0)
        positive = values[values > 0]
        if name != "solve_time" and positive.size and positive.max() > LOG_SCALE_SPAN * positive.min():
            ax.set_yscale("log")
            ax.yaxis.set_minor_formatter(NullFormatter())   # labelled decades only (minor labels collide)
        else:
            scale, unit = si_scale(values, unit)
            values = values / scale
        ax.plot(status["time"], values, lw=0.8)
        ax.set_ylabel(f"{label} [{unit}]" if unit else label)
        ax.grid(alpha=0.3)
        _shade_states(ax, run, float(status["time"][-1]))
    if held.any():
        axes[0, 0].plot(status["time"][held], np.zeros(int(held.sum())), "|", color="tab:red", ms=8,
                        label=f"held tick ({int(held.sum())})")
        axes[0, 0].legend(fontsize=7, loc=LEGEND_LOCATION)
    axes[0, 0].set_title("guidance status per tick")
    axes[-1, 0].set_xlabel("sim time [s]")
    _state_legend(figure, run)
    set_margins(figure)
    return save_figure(figure, path)
