"""Servoing the task from a streamed twist of the end effector or the object (no ROS).

A twist command ``(v_P, ω)`` is the velocity of the task chain's end frame
(the end effector, or the grasped object of a closed chain) at that frame's
origin P, in world axes (the mission turns a twist given in another frame's
axes into them). In the scene's screw formulation (thesis
§3.2, Eqs. A.4–A.5) the twist about the world origin is

    $ = [ω; v_P − ω × p_P]

and the task chain's joint rates are those of its normalised screws,
``S_t q̇_t = $`` on the screw system's rows (:func:`twist_rates`): the
chain's joints are the task variables (x, y, z and the angles), so the
command becomes rates of the task's primary variables. Guidance then solves
the closed chain for them at every tick as for any task.

:class:`TwistServo` shapes those rates into the task reference: each tick the
rate moves towards the command by at most ``max_acceleration · Δt``
(acceleration-limited, the command itself is never altered); with no command
for ``timeout`` s the target is zero, so the servo decelerates to a hold. A
command is refused (:class:`ServoError`) when it holds a non-finite number,
is stamped more than ``timeout`` s before or after the mission's time, asks a
rate above ``max_velocity``, or moves a variable the task does not impose.
Each tick's generator (:class:`ServoStep`) follows the shaped rate to the
next tick and then stops at ``max_acceleration``: the reference stays safe
if no further tick comes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from uvms_core.errors import UvmsError
from uvms_core.kinematics.scene import Scene
from uvms_mission.trajectories import TrajectoryGenerator, TrajectorySample
from uvms_mission.trajectories.base import Evaluation, FloatArray


class ServoError(UvmsError, ValueError):
    """A twist command refused, with the reason."""


@dataclass(frozen=True)
class ServoLimits:
    """``timeout`` (s) without a command before the servo stops; ``max_velocity`` (m/s or rad/s) the largest
    rate a command may ask of a task variable; ``max_acceleration`` (m/s² or rad/s²) of the shaped rates."""

    timeout: float = 0.2
    max_velocity: float = 0.5
    max_acceleration: float = 2.0

    def __post_init__(self) -> None:
        for name in ("timeout", "max_velocity", "max_acceleration"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ServoError(f"servo {name} must be a positive number, got {value!r}")


def twist_rates(scene: Scene, chain: str, linear: Sequence[float], angular: Sequence[float],
                rows: Sequence[int]) -> np.ndarray:
    """Rates of ``chain``'s variables (m/s or rad/s) that move its end frame with the twist ``(linear, angular)``
    (m/s at the frame's origin, rad/s; world frame): ``S_t q̇ = [ω; v_P − ω × p_P]`` on the screw system's
    ``rows`` of ``[ωx ωy ωz vx vy vz]``. :class:`ServoError` for a twist off those rows (a planar scene
    moves in x, y and about z only) or one the chain cannot follow."""
    omega, velocity = np.asarray(angular, float), np.asarray(linear, float)
    origin = scene.end_pose(chain)[:3, 3]
    screw = np.concatenate([omega, velocity - np.cross(omega, origin)])
    off = [k for k in range(6) if k not in rows and abs(screw[k]) > 1e-12]
    if off:
        names = ["angular.x", "angular.y", "angular.z", "linear.x", "linear.y", "linear.z"]
        raise ServoError(f"the scene's screw system keeps {[names[k] for k in rows]}; the twist moves "
                         f"{[names[k] for k in off]}")
    screws = scene.screws()[scene.chain_slice(chain)][:, list(rows)].T   # λ × n: the chain's columns of D
    wanted = screw[list(rows)]
    rates = np.linalg.lstsq(screws, wanted, rcond=None)[0]
    if np.linalg.norm(screws @ rates - wanted) > 1e-9 * (1.0 + np.linalg.norm(wanted)):
        raise ServoError(f"task chain {chain!r} cannot move along this twist at its current pose")
    return rates


class ServoStep(TrajectoryGenerator):
    """One servo tick: from ``(q0, v0)`` at ``t0`` the rate goes linearly to ``v1`` over ``dt`` s, then
    the variable stops at ``max_acceleration`` and holds until ``end_time`` (s)."""

    def __init__(self, t0: float, q0: float, v0: float, v1: float, dt: float, max_acceleration: float,
                 end_time: float) -> None:
        self._t0, self._q0, self._v0, self._v1, self._dt = t0, q0, v0, v1, dt
        self._ramp = (v1 - v0) / dt
        self._q1 = q0 + 0.5 * (v0 + v1) * dt
        self._braking = -math.copysign(max_acceleration, v1) if v1 else 0.0
        self._stop = abs(v1) / max_acceleration
        self._rest = self._q1 + 0.5 * v1 * self._stop
        super().__init__(t0, max(end_time, t0 + dt + self._stop + 1e-9))

    def _evaluate(self, t: FloatArray) -> Evaluation:
        tau = t - self._t0
        ramping, braking = tau <= self._dt, (tau > self._dt) & (tau <= self._dt + self._stop)
        after = np.clip(tau - self._dt, 0.0, self._stop)
        q = np.where(ramping, self._q0 + self._v0 * tau + 0.5 * self._ramp * tau**2,
                     np.where(braking, self._q1 + self._v1 * after + 0.5 * self._braking * after**2, self._rest))
        v = np.where(ramping, self._v0 + self._ramp * tau, np.where(braking, self._v1 + self._braking * after, 0.0))
        a = np.where(ramping, self._ramp, np.where(braking, self._braking, 0.0))
        return q, v, a


class TwistServo:
    """The servo's state: the last command's rates and when it came; active until it is at rest again."""

    def __init__(self, limits: ServoLimits, step: float) -> None:
        self.limits = limits
        self.step = step
        self.target: dict[str, float] = {}   # rates (m/s or rad/s) the last command asks, per variable
        self.received = -math.inf            # task time (s) of the last command
        self.active = False

    def command(self, now: float, stamp: float | None, rates: Mapping[str, float]) -> None:
        """Take a command's ``rates`` at task time ``now`` (s), stamped ``stamp`` (s; None: now)."""
        if stamp is not None and abs(stamp - now) > self.limits.timeout:
            raise ServoError(f"command stamped t = {stamp:.9g} s, {abs(stamp - now):.3g} s "
                             f"{'before' if stamp < now else 'after'} the mission's t = {now:.9g} s "
                             f"(timeout {self.limits.timeout:g} s)")
        fast = {v: r for v, r in rates.items() if abs(r) > self.limits.max_velocity}
        if fast:
            raise ServoError(f"the twist asks rates {fast} above max_velocity {self.limits.max_velocity:g}")
        self.target, self.received, self.active = dict(rates), now, True

    def stop(self) -> None:
        """Forget the command (a goal or a hold took over the task)."""
        self.target, self.received, self.active = {}, -math.inf, False

    def generators(self, t: float, reference: Mapping[str, TrajectorySample],
                   end_time: float) -> dict[str, TrajectoryGenerator]:
        """Tick ``t`` (s): each servoed variable's :class:`ServoStep` from its reference; empty once the servo
        timed out and is at rest (it is then inactive)."""
        fresh = t - self.received <= self.limits.timeout + 1e-9
        limit = self.limits.max_acceleration * self.step
        out: dict[str, TrajectoryGenerator] = {}
        for variable, rate in self.target.items():
            state = reference[variable]
            goal = rate if fresh else 0.0
            after = state.velocity + float(np.clip(goal - state.velocity, -limit, limit))
            out[variable] = ServoStep(t, state.position, state.velocity, after, self.step,
                                      self.limits.max_acceleration, end_time)
        if not fresh and all(abs(reference[v].velocity) < 1e-12 for v in self.target):
            self.stop()
            return {}
        return out
