"""Position kinematics of a recorded run and the scene geometry to draw.

The sim publishes only the hardware joints. With the scenario (``--scenario``
or the file the ``/uvms/active_chain`` message names) the recorded joints are
run through the scene's position kinematics (:func:`run_kinematics`):

- the *actual* value of a virtual variable (task ``q_t``, grasp ``q_r``, ...)
  of a closing chain is its closure coordinate (thesis Eq. 7.3): the inverse
  map of the chain applied to the pose of the link it closes on, with the
  hardware joints as recorded and the other virtual chains at the desired
  values of ``/uvms/task_reference``; this is how guidance measures ``q_a``,
  so the task error is ``wrap(q_d − q_a)`` over the primary variables. A
  virtual chain that closes no circuit (the object pose of a scene held by
  grasps) is imposed, not measured: its error shows in the grasp variables;
- end-effector and grasp errors: closure errors of the task and grasp circuits
  with the virtual chains at the desired values;
- closure residual: closure errors of every circuit with the virtual chains
  at guidance's reference ``q_r`` of the same instant;
- vehicle poses (travel, time moving), the scene pictures and the animation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from uvms_core.scene_builder import BuiltScene
from uvms_core.scene_geometry import chain_roles, virtual_variables
from uvms_mission.review.data import STAMP_TOLERANCE, JointSeries, Run
from uvms_ros.topics import REFERENCE_JOINT_STATES, TASK_REFERENCE


@dataclass
class Kinematics:
    """Position kinematics of the recorded joints, one row per ``/uvms/joint_states`` message.

    Angles in rad, lengths in m; NaN where an input of that instant is missing.
    """

    times: np.ndarray                    # (T,) sim time (s)
    positions: np.ndarray                # (T, F) scene positions: hardware as recorded, closing virtual chains
                                         #   at their closure coordinates (actual, Eq. 7.3), other virtual
                                         #   chains at q_d (primaries) or q_r
    closure: np.ndarray                  # (T, circuits) max |closure error|, virtual chains at q_r (m or rad)
    ee_position: np.ndarray              # (T, circuits) position error, virtual chains at q_d (m); NaN off
    ee_orientation: np.ndarray           # (T, circuits) orientation error, virtual chains at q_d (rad)
    closing: list[str]                   # closing chain of every circuit
    roles: dict[str, str]                # chain → role
    vehicles: dict[str, np.ndarray]      # vehicle chain → (T, 4, 4) poses
    measured: list[str]                  # scenario variables whose actual value is a closure coordinate
    variables: list[str]                 # scenario variable of every column of ``positions``

    def actual(self, name: str) -> np.ndarray:
        """(T,) actual value of a scenario variable (m or rad)."""
        return self.positions[:, self.variables.index(name)]


def scene_columns(built: BuiltScene, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """(scene columns, series columns) of the scene variables a series holds."""
    index = {name: k for k, name in enumerate(names)}
    pairs = [(column, index[name]) for column, name in enumerate(built.variables) if name in index]
    return np.array([p[0] for p in pairs], dtype=int), np.array([p[1] for p in pairs], dtype=int)


def matched_rows(times: np.ndarray, other: np.ndarray) -> np.ndarray:
    """For every time, the row of ``other`` with the same stamp (within STAMP_TOLERANCE), or -1."""
    if other.size == 0:
        return np.full(times.shape, -1)
    order = np.argsort(other, kind="stable")
    sorted_other = other[order]
    position = np.clip(np.searchsorted(sorted_other, times), 1, max(1, sorted_other.size - 1))
    left = np.clip(position - 1, 0, sorted_other.size - 1)
    right = np.clip(position, 0, sorted_other.size - 1)
    nearest = np.where(np.abs(sorted_other[left] - times) <= np.abs(sorted_other[right] - times), left, right)
    matched = order[nearest]
    return np.where(np.abs(other[matched] - times) <= STAMP_TOLERANCE, matched, -1)


def reference_series(run: Run) -> JointSeries | None:
    """``/uvms/reference_joint_states`` re-timed to the instant each reference is for.

    Guidance stamps ``q_r(t_{k+1})`` with ``t_k``; the copy's stamps are ``t_k + Δt``.
    """
    reference, step = run.series.get(REFERENCE_JOINT_STATES), run.step
    if reference is None or step is None:
        return None
    return JointSeries(reference.names, reference.stamps + step, reference.log_times, reference.positions,
                       reference.velocities)


def set_row(q: np.ndarray, columns: np.ndarray, values: np.ndarray) -> None:
    """Write the finite entries of ``values`` into ``q[columns]`` (a NaN keeps the value ``q`` holds)."""
    finite = np.isfinite(values)
    q[columns[finite]] = values[finite]


@dataclass
class _VirtualValues:
    """The virtual-chain values a JointState series gives each ``/uvms/joint_states`` row."""

    scene_columns: np.ndarray
    series_columns: np.ndarray
    series: JointSeries
    rows: np.ndarray                     # row of ``series`` per joint-state row, -1 when it lacks the instant

    @classmethod
    def of(cls, built: BuiltScene, series: JointSeries | None, times: np.ndarray) -> _VirtualValues | None:
        """The virtual variables of ``series`` matched to ``times`` (None without the series)."""
        if series is None:
            return None
        virtual = virtual_variables(built)
        scene_cols, series_cols = scene_columns(built, [n if n in virtual else "" for n in series.names])
        return cls(scene_cols, series_cols, series, matched_rows(times, series.stamps))

    def apply(self, q: np.ndarray, row: int) -> bool:
        """Write the values of joint-state ``row`` into scene positions ``q``; False when it has none."""
        if self.rows[row] < 0:
            return False
        set_row(q, self.scene_columns, self.series.positions[self.rows[row], self.series_columns])
        return True


def run_kinematics(run: Run) -> Kinematics | None:
    """Position kinematics of every recorded tick, or None without scenario or joint states.

    Per row: hardware joints from ``/uvms/joint_states``; virtual chains at the reference ``q_r`` of that
    instant (→ closure residual), then the primary virtual variables at ``q_d`` (→ end-effector and grasp
    errors) and the closing virtual chains at their closure coordinates (→ actual values). A value an
    instant lacks is carried over from the previous row (the scenario's initial configuration at first).
    """
    built, joints = run.built, run.joints
    if built is None or joints is None:
        return None
    scene = built.scene
    roles = chain_roles(built)
    closing = list(scene.closing_chains)
    rows = list(scene.system.rows)
    rotation_rows = [k for k, row in enumerate(rows) if row < 3]
    position_rows = [k for k, row in enumerate(rows) if row >= 3]
    virtual = virtual_variables(built)
    hardware_scene, hardware_cols = scene_columns(built, [n if n not in virtual else "" for n in joints.names])
    planned = _VirtualValues.of(built, reference_series(run), joints.stamps)
    desired = _VirtualValues.of(built, run.series.get(TASK_REFERENCE), joints.stamps)
    measured_chains = [name for name in closing if scene.chain(name).inverse is not None]
    ee_circuits = [k for k, name in enumerate(closing) if roles[name] in ("task", "grasp")]
    vehicle_chains = [name for name, role in roles.items() if role == "vehicle"]
    count = joints.stamps.size
    positions = np.empty((count, scene.dof))
    closure = np.full((count, len(closing)), np.nan)
    ee_position = np.full((count, len(closing)), np.nan)
    ee_orientation = np.full((count, len(closing)), np.nan)
    vehicles = {name: np.empty((count, 4, 4)) for name in vehicle_chains}
    start = scene.positions.copy()
    q = start.copy()
    try:
        for k in range(count):
            set_row(q, hardware_scene, joints.positions[k, hardware_cols])
            if planned is not None and planned.apply(q, k) and closing:
                scene.set_positions(q)
                closure[k] = np.max(np.abs(scene.closure_errors()), axis=1)
            if desired is not None and desired.apply(q, k) and ee_circuits:
                scene.set_positions(q)
                errors = scene.closure_errors()[ee_circuits]
                ee_position[k, ee_circuits] = np.linalg.norm(errors[:, position_rows], axis=1)
                ee_orientation[k, ee_circuits] = np.max(np.abs(errors[:, rotation_rows]), axis=1)
            scene.set_positions(q)
            for name in vehicle_chains:
                vehicles[name][k] = scene.link_pose(name)
            for name in measured_chains:
                q[scene.chain_slice(name)] = scene.closure_coordinates(name)
            positions[k] = q
    finally:
        scene.set_positions(start)
    measured = [v for name in measured_chains for v in built.variables[scene.chain_slice(name)]]
    return Kinematics(joints.stamps, positions, closure, ee_position, ee_orientation, closing, roles, vehicles,
                      measured, built.variables)
