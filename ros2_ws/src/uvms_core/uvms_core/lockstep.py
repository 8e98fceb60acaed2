"""Lockstep bookkeeping shared by the sim, mission and guidance nodes (no rclpy).

Time is integer nanoseconds of simulated time; tick k is at ``t_k = k Δt``.
Step k integrates from ``t_k`` to ``t_{k+1}``. Per tick (lockstep mode):

1. the sim publishes ``/clock = t_k`` and the actual joint states ``q_a(t_k)``,
   both stamped ``t_k``, then waits for the reference stamped ``t_k``;
2. the mission, on ``q_a(t_k)`` with ``k < N``, updates the operating state;
   if the model changes it publishes the new active chain (revision r + 1,
   latched) and every stage sample of step k again for the new primaries;
   else the task-reference samples ``(q_d, q̇_d)`` at the stage times of step k
   it has not published yet (:func:`new_sample_stamps`: ``t_{k+1}`` for Euler,
   ``t_k + Δt/2`` and ``t_{k+1}`` for RK4; at k = 0 also ``t_0``), each tagged
   with its chain revision;
3. guidance, once it holds ``q_a(t_k)``, every stage sample of step k
   (:class:`ReferenceBuffer`) and the active chain of the samples' revision,
   integrates the step and publishes ``q_r(t_{k+1})`` stamped ``t_k`` (the
   step it answers);
4. the sim applies it, advances to ``t_{k+1}`` and goes back to 1; after the
   last step (k = N − 1) it publishes ``q_a(t_N)`` and ends the run.

A tick after the first whose reference has not come within the sim's resend
period is sent again (same messages): a node restarted mid-run then gets ``q_a(t_k)``, the
mission answers a repeated ``q_a(t_k)`` with every stage sample of step k
again, and guidance answers each tick once. That is how a restarted mission
or guidance resumes a lockstep run.

:class:`LockstepGate` is the sim's side of step 3–4, including the wall-time
timeout that ends a run whose reference never comes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from uvms_core.errors import UvmsError

NANOSECONDS_PER_SECOND = 1_000_000_000
STAGE_FRACTIONS = {"euler": (0.0, 1.0), "rk4": (0.0, 0.5, 1.0)}  # stage times of a step, in units of Δt


class LockstepError(UvmsError, ValueError):
    """A lockstep input is inconsistent (the message says what and why)."""


def step_nanoseconds(step: float) -> int:
    """Δt in integer nanoseconds; it must be a positive whole number of 2 ns (RK4 needs Δt/2)."""
    if not (math.isfinite(step) and step > 0.0):
        raise LockstepError(f"step must be a positive time in s, got {step}")
    ns = round(step * NANOSECONDS_PER_SECOND)
    if ns < 2 or ns % 2:
        raise LockstepError(f"step {step} s is not a positive even number of nanoseconds")
    return ns


def tick_count(duration: float, step: float) -> int:
    """N = duration / Δt, the number of steps of a run (the scenario's duration must be a whole number of steps)."""
    n = round(duration / step)
    if n < 1 or abs(n * step - duration) > 1e-9 * max(1.0, duration):
        raise LockstepError(f"duration {duration} s is not a whole number of steps of {step} s")
    return n


def stage_stamps(k: int, step_ns: int, method: str) -> list[int]:
    """Stamps (ns) of the reference samples step k needs: ``t_k + c Δt`` for the method's stages c."""
    try:
        fractions = STAGE_FRACTIONS[method]
    except KeyError:
        raise LockstepError(f"unknown integration method {method!r} (use 'euler' or 'rk4')") from None
    return [k * step_ns + round(c * step_ns) for c in fractions]


def new_sample_stamps(k: int, step_ns: int, method: str) -> list[int]:
    """Stamps the mission publishes at tick k: step k's stage stamps except ``t_k``, sent at tick k − 1."""
    stamps = stage_stamps(k, step_ns, method)
    return stamps if k == 0 else stamps[1:]


def seconds(stamp_ns: int) -> float:
    """A stamp in s (the float time the task and the integrator are evaluated at)."""
    return stamp_ns / NANOSECONDS_PER_SECOND


def stamp_of(t: float) -> int:
    """The nanosecond stamp of the float time ``t`` (s), rounded to the nearest ns."""
    return round(t * NANOSECONDS_PER_SECOND)


def require_finite_values(what: str, names: Sequence[str], values: Sequence[float]) -> np.ndarray:
    """``values`` as an array; :class:`LockstepError` naming the variables when any is NaN or infinite."""
    array = np.asarray(values, dtype=float)
    if np.isfinite(array).all():
        return array
    bad = [name for name, value in zip(names, array) if not math.isfinite(value)]
    raise LockstepError(f"{what} are not finite for {bad}")


Reference = Callable[[float], tuple[np.ndarray, np.ndarray]]


class ReferenceBuffer:
    """Task-reference samples ``(q_d, q̇_d)`` of the primary variables by stamp (guidance side).

    Each sample carries the active-chain revision it was computed for; a sample
    for a stamp already held replaces it (the mission re-sends the samples of a
    step whose partition changed at its boundary).
    """

    def __init__(self) -> None:
        self._samples: dict[int, tuple[int, tuple[str, ...], np.ndarray, np.ndarray]] = {}

    def add(self, stamp_ns: int, revision: int, names: Sequence[str], positions: Sequence[float],
            velocities: Sequence[float]) -> None:
        """Store one sample; :class:`LockstepError` (nothing stored) if its lengths or values are bad."""
        if len(positions) != len(names) or len(velocities) != len(names):
            raise LockstepError(f"task reference has {len(names)} names, {len(positions)} positions and "
                                f"{len(velocities)} velocities")
        self._samples[stamp_ns] = (int(revision), tuple(names),
                                   require_finite_values("task reference positions", names, positions),
                                   require_finite_values("task reference velocities", names, velocities))

    def revision_at(self, stamp_ns: int) -> int | None:
        """The chain revision of the sample held at ``stamp_ns`` (None when there is none)."""
        sample = self._samples.get(stamp_ns)
        return None if sample is None else sample[0]

    def missing(self, stamps: Sequence[int], names: Sequence[str], revision: int) -> list[int]:
        """The stamps of ``stamps`` without a sample of ``revision`` over exactly ``names`` (column order)."""
        wanted = (int(revision), tuple(names))
        return [s for s in stamps if s not in self._samples or self._samples[s][:2] != wanted]

    def reference(self) -> Reference:
        """t ↦ (q_d(t), q̇_d(t)) from the stored samples (KeyError carrying the stamp when absent)."""
        def at(t: float) -> tuple[np.ndarray, np.ndarray]:
            _, _, positions, velocities = self._samples[stamp_of(t)]
            return positions, velocities
        return at

    def discard_before(self, stamp_ns: int) -> None:
        """Forget samples older than ``stamp_ns`` (steps already integrated)."""
        for stamp in [s for s in self._samples if s < stamp_ns]:
            del self._samples[stamp]


@dataclass
class LockstepGate:
    """The sim's wait for the reference of the tick it published (wall-time timeout in s).

    ``resend_period`` (s of wall time, ``inf``: never): a tick still waiting that
    long since it was last sent is due to be sent again (:meth:`resend_due`), so
    that a node restarted mid-run, which missed the volatile ``q_a(t_k)``, gets
    it. The timeout still counts from the first send.
    """

    timeout: float
    resend_period: float = math.inf
    expected_stamp: int | None = None
    deadline: float = math.inf
    sent_at: float = math.inf

    def expect(self, stamp_ns: int, now: float) -> None:
        """Tick ``stamp_ns`` was published at wall time ``now``: wait for its reference."""
        self.expected_stamp = stamp_ns
        self.deadline = now + self.timeout
        self.sent_at = now

    def resend_due(self, now: float) -> bool:
        """True (and the resend counted as done at ``now``) when the pending tick waited ``resend_period``."""
        if self.expected_stamp is None or now - self.sent_at < self.resend_period:
            return False
        self.sent_at = now
        return True

    def offer(self, stamp_ns: int) -> bool:
        """True (and stop waiting) when a reference stamped ``stamp_ns`` answers the pending tick.

        References for other stamps (late duplicates, another tick) are refused.
        """
        if self.expected_stamp is None or stamp_ns != self.expected_stamp:
            return False
        self.expected_stamp = None
        self.deadline = math.inf
        return True

    def timed_out(self, now: float) -> bool:
        """True when a tick waits longer than ``timeout`` for its reference."""
        return self.expected_stamp is not None and now > self.deadline


@dataclass(frozen=True)
class MissionTick:
    """What the mission does with joint states stamped at tick ``k``.

    ``action``: ``between`` (the stamp falls between ticks: ignored with a
    warning), ``behind`` (older than the tick the mission is on: ignored, its
    samples are out already), ``ignored`` (at or after the run's end, or the
    mission stopped), ``resend`` (``q_a(t_k)`` sent again: every stage sample of
    step k again, for a guidance restarted since) or ``tick`` (a new tick:
    ``verifyState`` and the samples of step k). For a ``tick``, ``joining``
    says the mission's first joint states are of a tick k > 0 (it joins a run
    in progress) and ``skipped`` that ticks were skipped since the last one
    (a realtime source), so step k's stage ``t_k`` was never sent.
    """

    action: str
    k: int
    joining: bool = False
    skipped: bool = False


class MissionSchedule:
    """The mission's side of the lockstep: which tick a joint-state stamp is, and what it asks for."""

    def __init__(self, step_ns: int, ticks: int) -> None:
        self._step_ns = step_ns
        self.ticks = ticks   # N: the mission runs ticks 0 … N − 1
        self.last_tick = -1  # the tick the mission is on (-1: none yet)

    def on_joint_states(self, stamp_ns: int, stopped: bool = False) -> MissionTick:
        """Classify joint states stamped ``stamp_ns`` (ns); a new tick becomes the one the mission is on."""
        k, remainder = divmod(stamp_ns, self._step_ns)
        if remainder:
            return MissionTick("between", k)
        if k < self.last_tick:
            return MissionTick("behind", k)
        if k >= self.ticks or stopped:
            return MissionTick("ignored", k)
        if k == self.last_tick:
            return MissionTick("resend", k)
        joining, skipped = self.last_tick < 0 < k, k != self.last_tick + 1
        self.last_tick = k
        return MissionTick("tick", k, joining, skipped)
