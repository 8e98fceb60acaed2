"""The scene as the suite's streams show it, for a 3D view: no rclpy here (the scene-view node is its shell).

:class:`SceneView` keeps the scene positions of a run from two streams, as the
mission's own scene does (:meth:`MissionSupervisor.observe
<uvms_mission.mission_core.MissionSupervisor.observe>`):

- ``/uvms/joint_states`` (``q_a``): the hardware joints, as measured;
- ``/uvms/task_reference`` (``q_d``): the primary variables' desired values.
  The virtual ones (task, object, grasps) are imposed where the task puts
  them; then a closing virtual chain with an inverse map is set to its
  closure coordinates (thesis Eq. 7.3), so the task frame of a task that
  closes on an end effector is where that end effector actually is. With
  the virtual primaries at ``q_d``, the task chain's end is the task
  *target*, and the targets of the frames drawn so far are its path.

At most once per ``period_ns`` of joint-state stamps it gives a
:class:`SceneFrame`: the scene's geometry (:func:`uvms_core.scene_geometry.scene_geometry`)
at the joint states of that stamp, the task target and the target's path. A
joint-state stamp that is not later than the last frame's (a tick sent again)
gives none.

A frame at ``t`` takes the ``q_d`` samples stamped before ``t`` (kept in
stamp order until then): the mission sends the samples of step k on
``q_a(t_k)``, so the target is the latest sample of the steps before. In
lockstep those are published before ``q_a(t)`` (the sim stepped with the
reference guidance computed from them), so they arrive first and a run's
recorded frames are the same run after run.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from uvms_core.scene_builder import BuiltScene
from uvms_core.scene_geometry import SceneGeometry, scene_geometry, task_chain, virtual_variables

PATH_POINTS = 2000   # task-target positions kept for the drawn path (the oldest go first beyond that)
WAITING_SAMPLES = 1000  # q_d samples kept until a frame takes them (beyond that the oldest is taken at once)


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
        self._waiting: deque[tuple[int, list[str], list[float]]] = deque()   # q_d samples not taken yet
        self._measured = [name for name in scene.closing_chains if scene.chain(name).inverse is not None]
        self._task = task_chain(built)
        self._path: deque[np.ndarray] = deque(maxlen=path_points)
        self._last_ns: int | None = None
        self.moved_obstacles: dict[str, list[float]] = {}

    @staticmethod
    def _sorted(names: Sequence[str], positions: Sequence[float],
                taken: set[str]) -> tuple[list[str], list[float], list[str]]:
        """(names, values) of the finite values of ``taken`` names, and the names refused (any other
        name, or a non-finite value)."""
        kept_names, kept_values, refused = [], [], []
        for name, value in zip(names, positions):
            if name in taken and math.isfinite(value):
                kept_names.append(name)
                kept_values.append(float(value))
            else:
                refused.append(name)
        return kept_names, kept_values, refused

    def take_desired(self, stamp_ns: int, names: Sequence[str], positions: Sequence[float]) -> list[str]:
        """The mission's ``q_d`` sample at ``stamp_ns`` (m, rad), kept for the frames after that stamp
        (beyond :data:`WAITING_SAMPLES` waiting, the oldest is taken at once). Returns the names refused
        (unknown or non-finite)."""
        kept, values, refused = self._sorted(names, positions, set(self._column))
        if len(self._waiting) >= WAITING_SAMPLES:
            _, oldest_names, oldest_values = self._waiting.popleft()
            self._desired.update(zip(oldest_names, oldest_values))
        self._waiting.append((stamp_ns, kept, values))
        return refused

    def take_joint_states(self, stamp_ns: int, names: Sequence[str],
                          positions: Sequence[float]) -> tuple[SceneFrame | None, list[str]]:
        """The measured joints ``q_a`` at ``stamp_ns``; returns the frame when one is due (else None) and
        the names refused (no hardware joint of the scene, or a non-finite value)."""
        kept, values, refused = self._sorted(names, positions, self._hardware)
        for name, value in zip(kept, values):
            self._q[self._column[name]] = value
        if not self.due(stamp_ns):
            return None, refused
        self._last_ns = stamp_ns
        return self._frame(stamp_ns), refused

    def due(self, stamp_ns: int) -> bool:
        """True when joint states stamped ``stamp_ns`` give a frame: the first, or ``period_ns`` after the last."""
        return self._last_ns is None or stamp_ns >= self._last_ns + self._period_ns

    def _frame(self, stamp_ns: int) -> SceneFrame:
        while self._waiting and self._waiting[0][0] < stamp_ns:
            _, names, values = self._waiting.popleft()
            self._desired.update(zip(names, values))
        for name, value in self._desired.items():
            if name in self._virtual:
                self._q[self._column[name]] = value    # virtual primaries where the task imposes them
        imposed = self._q.copy()
        scene = self._built.scene
        scene.set_positions(self._q)
        for name in self._measured:
            self._q[scene.chain_slice(name)] = scene.closure_coordinates(name)
        geometry = scene_geometry(self._built, self._q, self.moved_obstacles)
        target = None
        if self._task is not None and self._desired:
            scene.set_positions(imposed)
            target = scene.end_pose(self._task)   # through the task chain's own joints, at q_d
            self._path.append(target[:3, 3].copy())
            scene.set_positions(self._q)
        return SceneFrame(stamp_ns, geometry, target, np.array(self._path).reshape(-1, 3))
