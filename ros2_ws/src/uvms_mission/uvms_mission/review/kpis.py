"""Key performance indicators of a run (:func:`compute_kpis`), each a :class:`Kpi` with its definition.

Task errors (desired ``q_d`` vs actual ``q_a``), end-effector, grasp and
closure errors by the scene's kinematics, vehicle travel and time moving,
operating-state switches and the joint-velocity jumps at them, guidance's
status per tick, and the sim's real-time factor. A KPI the bag lacks the
data for has no value and a note saying what is missing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from uvms_core.kinematics.screws import wrap_angle
from uvms_core.messages import FLAG_HOLD
from uvms_core.scene_geometry import virtual_variables
from uvms_mission.review.data import STAMP_TOLERANCE, JointSeries, Run
from uvms_mission.review.kinematics import Kinematics, matched_rows
from uvms_ros.topics import (
    DIAGNOSTICS,
    GUIDANCE_STATUS,
    JOINT_STATES,
    OPERATING_STATE,
    REFERENCE_JOINT_STATES,
    TASK_REFERENCE,
)

SWITCH_WINDOW = 0.05          # s: velocity jumps are looked for this close to a switch
MOVING_SPEED = 0.01           # m/s: a vehicle faster than this is moving
MOVING_RATE = 0.01            # rad/s: ... or turning faster than this


@dataclass
class Kpi:
    """One key performance indicator; ``value`` is None when the bag lacks what it needs (``note`` says why)."""

    name: str
    value: float | int | None
    unit: str
    description: str
    note: str = ""
    detail: Any = None

    def to_json(self) -> dict[str, Any]:
        """The KPI as a JSON object."""
        out = {"value": self.value, "unit": self.unit, "description": self.description}
        if self.note:
            out["note"] = self.note
        if self.detail is not None:
            out["detail"] = self.detail
        return out


def _finite(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return values[np.isfinite(values)]


def finite_max(values: np.ndarray) -> float | None:
    """Max over the finite entries, None without any."""
    finite = _finite(values)
    return float(np.max(finite)) if finite.size else None


def _row_max(values: np.ndarray) -> np.ndarray:
    """Max of each row over its finite entries (NaN for a row without any)."""
    finite = np.isfinite(values)
    rows = np.max(np.where(finite, values, -np.inf), axis=1, initial=-np.inf)
    return np.where(finite.any(axis=1), rows, np.nan)


def _rms(values: np.ndarray) -> float | None:
    finite = _finite(values)
    return float(np.sqrt(np.mean(finite**2))) if finite.size else None


@dataclass
class TaskErrors:
    """Desired (``/uvms/task_reference``) and actual primary variables at the task-reference stamps."""

    times: np.ndarray                 # (T,) sim time (s) of each task-reference message
    names: list[str]                  # every variable the task reference names
    desired: np.ndarray               # (T, n) q_d (m or rad); NaN where a message lacks the variable
    actual: np.ndarray                # (T, n) q_a (m or rad); NaN where not measured or not recorded
    errors: np.ndarray                # (T, n) q_d − q_a, angles wrapped to (−π, π] when the scene is known
    unmeasured: dict[str, str]        # variable → why it has no actual value


def task_errors(run: Run, kinematics: Kinematics | None) -> TaskErrors | None:
    """Desired vs actual task variables, or None when the task reference or the joint states are not recorded.

    Actual values: hardware joints as recorded; virtual variables of closing chains by their closure
    coordinates (:func:`run_kinematics`, needs the scenario); without the scenario only what
    ``/uvms/joint_states`` holds.
    """
    desired, joints = run.series.get(TASK_REFERENCE), run.joints
    if desired is None or joints is None:
        return None
    rows = matched_rows(desired.stamps, joints.stamps)
    valid = rows >= 0
    built = run.built
    virtual = virtual_variables(built) if built is not None else set()
    actual = np.full(desired.positions.shape, np.nan)
    unmeasured: dict[str, str] = {}
    revolute = np.zeros(len(desired.names), dtype=bool)
    for column, name in enumerate(desired.names):
        if name in virtual and kinematics is not None and name in kinematics.measured:
            source = kinematics.actual(name)
        elif name not in virtual and name in joints.names:
            source = joints.positions[:, joints.column(name)]
        else:
            unmeasured[name] = ("imposed, not measured: its chain closes no circuit (its error shows in the "
                                "grasp variables)" if name in virtual else
                                f"not in {run.topic(JOINT_STATES)}; a virtual variable's actual value needs the "
                                "scenario")
            continue
        actual[valid, column] = source[rows[valid]]
        if built is not None:
            revolute[column] = bool(built.scene.revolute_mask[built.scene.indices([built.scene_name[name]])][0])
    errors = desired.positions - actual
    errors[:, revolute] = wrap_angle(errors[:, revolute])
    return TaskErrors(desired.stamps, list(desired.names), desired.positions, actual, errors, unmeasured)


def error_norm(errors: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row over its finite entries (NaN for a row without any)."""
    finite = np.isfinite(errors)
    norm = np.sqrt(np.sum(np.where(finite, errors, 0.0) ** 2, axis=1))
    return np.where(finite.any(axis=1), norm, np.nan)


def _missing(what: str) -> str:
    return f"not recorded: {what}"


def compute_kpis(run: Run, kinematics: Kinematics | None) -> list[Kpi]:
    """Every KPI of a run (see the module docstring and each KPI's description)."""
    kpis: list[Kpi] = []
    kpis += _task_kpis(run, kinematics)
    kpis += _kinematic_kpis(run, kinematics)
    kpis += _switch_kpis(run)
    kpis += _status_kpis(run)
    kpis.append(_real_time_factor(run))
    return kpis


def _task_kpis(run: Run, kinematics: Kinematics | None) -> list[Kpi]:
    result = task_errors(run, kinematics)
    description = (f"norm over the primary variables of q_d ({run.topic(TASK_REFERENCE)}) − q_a (hardware joints as "
                   f"recorded, virtual variables by closure of the scene), angles wrapped")
    if result is None:
        note = _missing(f"{run.topic(TASK_REFERENCE)} or {run.topic(JOINT_STATES)}")
        return [Kpi("task_error_max", None, "m or rad", description, note),
                Kpi("task_error_rms", None, "m or rad", description, note)]
    norm = error_norm(result.errors)
    per_variable = {name: finite_max(np.abs(result.errors[:, k])) for k, name in enumerate(result.names)}
    note = "; ".join(f"{name}: {why}" for name, why in _grouped(result.unmeasured).items())
    return [Kpi("task_error_max", finite_max(norm), "m or rad", "max over time of the " + description, note,
                detail=per_variable),
            Kpi("task_error_rms", _rms(norm), "m or rad", "RMS over time of the " + description, note)]


def _grouped(reasons: dict[str, str]) -> dict[str, str]:
    """``{"q_t1, q_t2": reason}`` from ``{"q_t1": reason, "q_t2": reason}``."""
    names: dict[str, list[str]] = {}
    for name, reason in reasons.items():
        names.setdefault(reason, []).append(name)
    return {", ".join(members): reason for reason, members in names.items()}


def _kinematic_kpis(run: Run, kinematics: Kinematics | None) -> list[Kpi]:
    names = [("ee_position_error_max", "m"), ("ee_position_error_rms", "m"), ("ee_orientation_error_max", "rad"),
             ("grasp_position_error_max", "m"), ("grasp_orientation_error_max", "rad"),
             ("closure_residual_fk_max", "m or rad"), ("vehicle_travel", "m"), ("vehicle_time_moving", "s")]
    descriptions = {
        "ee_position_error_max": "max over time and task/grasp circuits of the position closure error with the "
                                 "recorded joints and the desired virtual chains (q_d)",
        "ee_position_error_rms": "RMS over time of the largest task/grasp position closure error",
        "ee_orientation_error_max": "max orientation closure error of the task/grasp circuits (desired virtual chains)",
        "grasp_position_error_max": "max position closure error of the grasp circuits (desired virtual chains)",
        "grasp_orientation_error_max": "max orientation closure error of the grasp circuits (desired virtual chains)",
        "closure_residual_fk_max": f"max |closure error| of every circuit with the recorded joints and the virtual "
                                   "chains at guidance's reference q_r of the same instant "
                                   f"({run.topic(REFERENCE_JOINT_STATES)})",
        "vehicle_travel": "path length of the vehicle reference points (sum over vehicles)",
        "vehicle_time_moving": f"sim time during which any vehicle moves faster than {MOVING_SPEED} m/s "
                               f"or turns faster than {MOVING_RATE} rad/s",
    }
    if kinematics is None:
        note = f"needs the scenario (--scenario) and {run.topic(JOINT_STATES)}"
        return [Kpi(name, None, unit, descriptions[name], note) for name, unit in names]
    ee = [k for k, c in enumerate(kinematics.closing) if kinematics.roles[c] in ("task", "grasp")]
    grasp = [k for k, c in enumerate(kinematics.closing) if kinematics.roles[c] == "grasp"]
    per_tick = _row_max(kinematics.ee_position[:, ee])
    values: dict[str, Any] = {
        "ee_position_error_max": finite_max(per_tick),
        "ee_position_error_rms": _rms(per_tick),
        "ee_orientation_error_max": finite_max(kinematics.ee_orientation[:, ee]) if ee else None,
        "grasp_position_error_max": finite_max(kinematics.ee_position[:, grasp]) if grasp else None,
        "grasp_orientation_error_max": finite_max(kinematics.ee_orientation[:, grasp]) if grasp else None,
        "closure_residual_fk_max": finite_max(kinematics.closure),
    }
    notes = {
        "ee_position_error_max": "" if ee else "the scene has no task or grasp circuit",
        "grasp_position_error_max": "" if grasp else "the scene has no grasp chain",
        "closure_residual_fk_max": "" if kinematics.closing else "the scene has no circuit",
    }
    notes["ee_position_error_rms"] = notes["ee_orientation_error_max"] = notes["ee_position_error_max"]
    notes["grasp_orientation_error_max"] = notes["grasp_position_error_max"]
    if values["ee_position_error_max"] is None and ee:
        notes["ee_position_error_max"] = notes["ee_position_error_rms"] = _missing(run.topic(TASK_REFERENCE))
    if values["closure_residual_fk_max"] is None and kinematics.closing:
        notes["closure_residual_fk_max"] = _missing(run.topic(REFERENCE_JOINT_STATES))
    travel, moving, per_vehicle = vehicle_motion(kinematics)
    values["vehicle_travel"], values["vehicle_time_moving"] = travel, moving
    kpis = [Kpi(name, values[name], unit, descriptions[name], notes.get(name, "")) for name, unit in names]
    kpis[-2].detail = {name: v[0] for name, v in per_vehicle.items()}
    kpis[-1].detail = {name: v[1] for name, v in per_vehicle.items()}
    return kpis


def _rotation_angle(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Angle (rad) of the relative rotation between two stacks of poses."""
    relative = np.einsum("kji,kjl->kil", first[:, :3, :3], second[:, :3, :3])
    return np.arccos(np.clip((np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))


def vehicle_motion(kinematics: Kinematics) -> tuple[float | None, float | None, dict[str, tuple[float, float]]]:
    """(total travel m, time any vehicle moves s, vehicle → (travel, time moving))."""
    if not kinematics.vehicles or kinematics.times.size < 2:
        return None, None, {}
    dt = np.diff(kinematics.times)
    any_moving = np.zeros(dt.size, dtype=bool)
    per_vehicle = {}
    for name, poses in kinematics.vehicles.items():
        step = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
        turn = _rotation_angle(poses[:-1], poses[1:])
        moving = (step > MOVING_SPEED * dt) | (turn > MOVING_RATE * dt)
        any_moving |= moving
        per_vehicle[name] = (float(np.sum(step)), float(np.sum(dt[moving])))
    return sum(v[0] for v in per_vehicle.values()), float(np.sum(dt[any_moving])), per_vehicle


def velocity_jump(joints: JointSeries, time: float) -> float | None:
    """Max |Δ velocity| between consecutive joint-state samples ending within SWITCH_WINDOW of ``time``
    (boundary included: a sample SWITCH_WINDOW away counts whatever the rounding of its stamp)."""
    later = np.nonzero(np.abs(joints.stamps[1:] - time) <= SWITCH_WINDOW + STAMP_TOLERANCE)[0] + 1
    if later.size == 0:
        return None
    jumps = np.abs(joints.velocities[later] - joints.velocities[later - 1])
    return finite_max(jumps)


def _switch_kpis(run: Run) -> list[Kpi]:
    jump_description = (f"max |Δ joint velocity| between consecutive {run.topic(JOINT_STATES)} samples within "
                        f"±{SWITCH_WINDOW} s of a switch")
    if not run.recorded(OPERATING_STATE):
        note = _missing(run.topic(OPERATING_STATE))
        return [Kpi("state_switches", None, "", "operating-state changes", note),
                Kpi("velocity_jump_at_switch_max", None, "m/s or rad/s", jump_description, note)]
    switches = [{"time": s.time, "system": s.system, "from": s.before, "to": s.after} for s in run.switches]
    jumps = [velocity_jump(run.joints, s.time) if run.joints is not None else None for s in run.switches]
    for entry, jump in zip(switches, jumps):
        entry["velocity_jump"] = jump
    known = [j for j in jumps if j is not None]
    note = "" if run.switches else "no switch"
    if run.switches and run.joints is None:
        note = _missing(run.topic(JOINT_STATES))
    return [Kpi("state_switches", len(run.switches), "", "operating-state changes (times in detail)", detail=switches),
            Kpi("velocity_jump_at_switch_max", max(known) if known else None, "m/s or rad/s", jump_description, note)]


def _status_kpis(run: Run) -> list[Kpi]:
    status = run.status
    flags = status.get("flags")
    held = (flags.astype(np.int64) & FLAG_HOLD) != 0 if flags is not None else None
    solved = ~held if held is not None else slice(None)
    specs = [("solve_time_median", "ms", "solve_time", lambda v: float(np.median(v)) * 1e3,
              "median guidance solve time over the ticks that solved (not held)"),
             ("solve_time_p99", "ms", "solve_time", lambda v: float(np.percentile(v, 99)) * 1e3,
              "99th percentile (linear interpolation) of the guidance solve time over the ticks that solved"),
             ("condition_number_max", "", "condition_number", lambda v: float(np.max(v)),
              "max condition number of N_s (2-norm)"),
             ("closure_residual_max", "m or rad", "closure_residual", lambda v: float(np.max(v)),
              "max closure residual reported by guidance (its reference q_r, position kinematics)")]
    kpis = []
    for name, unit, source, reduce, description in specs:
        values = status.get(source, np.array([]))
        values = _finite(values[solved] if name.startswith("solve_time") and values.size else values)
        note = "" if values.size else _missing(f"{run.topic(GUIDANCE_STATUS)}.{source}")
        if not values.size and source in status:
            note = "guidance held every tick"
        kpis.append(Kpi(name, reduce(values) if values.size else None, unit, description, note))
    kpis.append(Kpi("guidance_held_ticks", int(np.sum(held)) if held is not None else None, "",
                    "ticks on which guidance held the last safe reference (FLAG_HOLD)",
                    "" if held is not None else _missing(f"{run.topic(GUIDANCE_STATUS)}.flags")))
    return kpis


def _real_time_factor(run: Run) -> Kpi:
    description = ("simulated time / wall time of the sim's stepping, from its final OK 'run complete' "
                   f"diagnostic on {run.topic(DIAGNOSTICS)}")
    values = run.run_complete
    if values is None:
        reason = "not available: no 'run complete' diagnostic in the bag"
        if not run.complete:
            reason += " (the recording was cut short)"
        return Kpi("real_time_factor", None, "", description, reason)
    try:
        detail = {"wall_time_s": float(values["wall_time"])}
        if "sim_time" in values:
            detail["sim_time_s"] = float(values["sim_time"])
        factor = float(values["real_time_factor"])
    except ValueError as error:
        return Kpi("real_time_factor", None, "", description,
                   f"not available: unreadable run-complete diagnostic: {error}")
    return Kpi("real_time_factor", factor, "", description, detail=detail)


def format_value(value: Any) -> str:
    """A KPI value for a table."""
    if value is None:
        return "–"
    if isinstance(value, int):
        return str(value)
    return f"{value:.4g}"


def kpi_table(kpis: Sequence[Kpi]) -> str:
    """The KPIs as a Markdown table."""
    lines = ["| KPI | value | unit | note |", "|---|---|---|---|"]
    for kpi in kpis:
        note = kpi.note
        if kpi.name == "state_switches" and kpi.detail:
            note = ", ".join(f"{s['system']} {s['from']}→{s['to']} at {s['time']:.2f} s" for s in kpi.detail)
        lines.append(f"| {kpi.name} | {format_value(kpi.value)} | {kpi.unit} | {note} |")
    return "\n".join(lines)
