"""The scene as the suite's streams show it, for a 3D view: no rclpy here (the scene-view node is its shell).

:class:`SceneView` keeps the scene positions of a run from three streams, as
the review reads a bag (:mod:`uvms_mission.review.kinematics`):

- ``/uvms/joint_states`` (``q_a``): the hardware joints, as measured;
- ``/uvms/reference_joint_states`` (``q_r``): the virtual chains where guidance
  put them; a closing virtual chain with an inverse map is then set to its
  closure coordinates (thesis Eq. 7.3), so the task frame of a task that closes
  on an end effector is where that end effector actually is;
- ``/uvms/task_reference`` (``q_d``): the primary variables' desired values;
  with them the task chain's end is the task *target*, and the targets of the
  frames drawn so far are its path.

At most once per ``period_ns`` of joint-state stamps it gives a
:class:`SceneFrame`: the scene's geometry (:func:`uvms_core.scene_geometry.scene_geometry`)
at the joint states of that stamp, the task target and the target's path. A
joint-state stamp that is not later than the last frame's (a tick sent again)
gives none.

A frame at ``t`` takes the ``q_r`` and ``q_d`` values stamped before ``t``
(kept in stamp order until then). Guidance stamps ``q_r(t_k)`` with
``t_{k-1}``, so that is the reference of the frame's own instant; the mission
sends the ``q_d`` samples of step k on ``q_a(t_k)``, so the target is the
latest sample of the steps before. Both were sent before ``q_a(t)`` was, so a
lockstep run gives the same frames every time.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from uvms_core.scene_builder import BuiltScene
from uvms_core.scene_geometry import SceneGeometry, scene_geometry, task_chain, virtual_variables

PATH_POINTS = 2000   # task-target positions kept for the drawn path (the oldest go first beyond that)
WAITING_SAMPLES = 1000  # q_r / q_d messages kept until a frame takes them (beyond that the oldest applies at once)


@dataclass(frozen=True)
class SceneFrame:
    """What a 3D view draws at one instant (world frame, m)."""

    stamp_ns: int
    geometry: SceneGeometry
    target: np.ndarray | None    # (4, 4) end of the task chain at q_d, None without task chain or q_d yet
    path: np.ndarray             # (n, 3) task-target positions of this and the earlier frames


class SceneView:
    """Scene positions of a run from its streams and, once per ``period_ns`` of stamps, a :class:`SceneFrame`."""

    def __init__(self, built: BuiltScene, period_ns: int, path_points: int = PATH_POINTS) -> None:
        if period_ns <= 0:
            raise ValueError(f"the period between frames must be positive, got {period_ns} ns")
        self._built = built
        self._period_ns = period_ns
        scene = built.scene
        self._column = {name: k for k, name in enumerate(built.variables)}
        virtual = virtual_variables(built)
        self._virtual = {name for name in self._column if name in virtual}
        self._hardware = set(self._column) - self._virtual
        self._q = scene.positions.copy()          # the scenario's initial configuration until streams arrive
        self._desired: dict[str, float] = {}
        self._waiting_references: deque[tuple[int, list[str], list[float]]] = deque()
        self._waiting_desired: deque[tuple[int, list[str], list[float]]] = deque()
        self._measured = [name for name in scene.closing_chains if scene.chain(name).inverse is not None]
        self._task = task_chain(built)
        self._path: deque[np.ndarray] = deque(maxlen=path_points)
        self._last_ns: int | None = None
        self.moved_obstacles: dict[str, list[float]] = {}

    @staticmethod
    def _sorted(names: Sequence[str], positions: Sequence[float], taken: set[str],
                skipped: frozenset[str] | set[str] = frozenset()) -> tuple[list[str], list[float], list[str]]:
        """(names, values) of the finite values of ``taken`` names, and the names refused: any name
        neither taken nor ``skipped``, or a non-finite value."""
        kept_names, kept_values, refused = [], [], []
        for name, value in zip(names, positions):
            if name in taken and math.isfinite(value):
                kept_names.append(name)
                kept_values.append(float(value))
            elif name not in skipped:
                refused.append(name)
        return kept_names, kept_values, refused

    def _wait(self, queue: deque[tuple[int, list[str], list[float]]], stamp_ns: int, names: list[str],
              values: list[float], apply: Callable[[list[str], list[float]], None]) -> None:
        if len(queue) >= WAITING_SAMPLES:
            _, oldest_names, oldest_values = queue.popleft()
            apply(oldest_names, oldest_values)
        queue.append((stamp_ns, names, values))

    def _set_positions(self, names: list[str], values: list[float]) -> None:
        for name, value in zip(names, values):
            self._q[self._column[name]] = value

    def _set_desired(self, names: list[str], values: list[float]) -> None:
        self._desired.update(zip(names, values))

    def take_reference(self, stamp_ns: int, names: Sequence[str], positions: Sequence[float]) -> list[str]:
        """Guidance's ``q_r`` stamped ``stamp_ns`` (m, rad): its virtual variables are kept for the frames
        after that stamp, its hardware joints passed over (the view draws those as measured). Returns
        the names refused (unknown, or non-finite)."""
        kept, values, refused = self._sorted(names, positions, self._virtual, self._hardware)
        self._wait(self._waiting_references, stamp_ns, kept, values, self._set_positions)
        return refused

    def take_desired(self, stamp_ns: int, names: Sequence[str], positions: Sequence[float]) -> list[str]:
        """The mission's ``q_d`` sample at ``stamp_ns`` (m, rad): kept for the task target of the frames
        after that stamp. Returns the names refused (unknown or non-finite)."""
        kept, values, refused = self._sorted(names, positions, set(self._column))
        self._wait(self._waiting_desired, stamp_ns, kept, values, self._set_desired)
        return refused

    def take_joint_states(self, stamp_ns: int, names: Sequence[str],
                          positions: Sequence[float]) -> tuple[SceneFrame | None, list[str]]:
        """The measured joints ``q_a`` at ``stamp_ns``; returns the frame when one is due (else None) and
        the names refused (no hardware joint of the scene, or a non-finite value)."""
        kept, values, refused = self._sorted(names, positions, self._hardware)
        self._set_positions(kept, values)
        if self._last_ns is not None and stamp_ns < self._last_ns + self._period_ns:
            return None, refused
        self._last_ns = stamp_ns
        return self._frame(stamp_ns), refused

    def _frame(self, stamp_ns: int) -> SceneFrame:
        for queue, apply in ((self._waiting_references, self._set_positions),
                             (self._waiting_desired, self._set_desired)):
            while queue and queue[0][0] < stamp_ns:
                _, names, values = queue.popleft()
                apply(names, values)
        scene = self._built.scene
        scene.set_positions(self._q)
        for name in self._measured:
            self._q[scene.chain_slice(name)] = scene.closure_coordinates(name)
        geometry = scene_geometry(self._built, self._q, self.moved_obstacles)
        target = None
        if self._task is not None and self._desired:
            desired = self._q.copy()
            for name, value in self._desired.items():
                desired[self._column[name]] = value
            scene.set_positions(desired)
            target = scene.end_pose(self._task)   # through the task chain's own joints, at q_d
            self._path.append(target[:3, 3].copy())
            scene.set_positions(self._q)
        return SceneFrame(stamp_ns, geometry, target, np.array(self._path).reshape(-1, 3))
