"""Trajectory generators for one scalar variable (a joint, a vehicle or a task coordinate).

Every generator implements :class:`TrajectoryGenerator`: ``at(t)`` returns a
:class:`TrajectorySample` (position, velocity, acceleration), ``sample(times)``
evaluates a whole array of times at once and ``steps(dt)`` iterates over fixed
time steps.

Units: time in s; position in m or rad (whatever the variable is), velocity in
m/s or rad/s, acceleration in m/s² or rad/s².

Generators (the names of the thesis's Kast classes in brackets):

* :class:`LinearPoly` (``TrajLinearPoly``) -- rest-to-rest quintic per segment
  between waypoints: the variable stops at every waypoint.
* :class:`Spline` (``TrajSpline``) -- cubic spline through the waypoints, clamped
  (given end velocities, default zero) or natural.
* :class:`Const` (``TrajConst``) -- a constant value.
* :class:`SequenceGenerator` (``TrajSequence``) -- generators placed back to
  back in time.  Unlike the thesis, every join is continuous in position,
  velocity and acceleration, and the variable stops at a join only when asked to.
* :class:`Transition` -- a quintic Hermite polynomial from a variable's current
  position, velocity and acceleration to a target state; :func:`transition_duration`
  picks its duration from velocity and acceleration limits.
* :class:`Handoff` -- a transition from the current state into a generator, then
  the generator itself: the tool that removes the velocity jumps the thesis
  reports at segment and operating-state switches.
* :class:`Delayed` -- a generator later by a delay (a task resumed after a hold).

Outside ``[start_time, end_time]`` every generator holds its boundary position
with zero velocity and zero acceleration: before the start it holds the start
position, after the end the end position.  If a generator ends (or starts) with a
non-zero velocity, the held values therefore jump at the boundary; use
:class:`Handoff` or :class:`SequenceGenerator` to continue a motion smoothly.

Invalid input raises :class:`TrajectoryError` (a ``ValueError``) with a message
that names the argument and the reason.  Nothing is clamped silently.

Modules: :mod:`~uvms_mission.trajectories.base` (the interface, samples,
validation), :mod:`~uvms_mission.trajectories.polynomial` (piecewise and quintic
Hermite polynomials, :class:`LinearPoly`, :class:`Const`),
:mod:`~uvms_mission.trajectories.spline`, :mod:`~uvms_mission.trajectories.sequence`
and :mod:`~uvms_mission.trajectories.transition` (:class:`Transition`,
:func:`transition_duration`, :class:`Handoff`).
"""

from uvms_mission.trajectories.base import TrajectoryError, TrajectoryGenerator, TrajectorySample
from uvms_mission.trajectories.polynomial import Const, LinearPoly
from uvms_mission.trajectories.sequence import Delayed, SequenceGenerator
from uvms_mission.trajectories.spline import Spline
from uvms_mission.trajectories.transition import Handoff, Transition, transition_duration

__all__ = [
    "Const",
    "Delayed",
    "Handoff",
    "LinearPoly",
    "SequenceGenerator",
    "Spline",
    "TrajectoryError",
    "TrajectoryGenerator",
    "TrajectorySample",
    "Transition",
    "transition_duration",
]
