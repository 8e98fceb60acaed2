"""When guidance runs step k, and on which inputs: the node's tick scheduling without ROS.

Guidance receives three inputs (:mod:`uvms_core.lockstep`): the latched
active chain, the task-reference samples ``(q_d, q̇_d)`` of each step's stage
stamps, and the actual joints ``q_a(t_k)``. :class:`GuidanceScheduler` keeps
them and decides when step k is integrated by :meth:`GuidanceCore.step
<uvms_core.guidance_core.GuidanceCore.step>` (or held):

- **lockstep** (:meth:`GuidanceScheduler.lockstep_tick`, called on every
  input): step k runs once ``q_a(t_k)``, every stage sample of step k and the
  active chain of the samples' revision are in, once per tick. The revision of
  step k is that of its last stage sample, which the mission sends on
  ``q_a(t_k)``: a change of model at ``t_k`` comes with a new chain and every
  sample of step k again. A step one of whose samples was refused holds at
  once (no valid one is coming).
- **realtime** (:meth:`GuidanceScheduler.realtime_tick`, called by a wall-time
  timer): the newest ``q_a`` is solved when its samples are in; joint states
  older than ``stale_timeout`` s (:meth:`GuidanceScheduler.staleness_check`
  looks between timer ticks), or samples still missing ``stale_timeout`` s
  after the last solved tick, give a hold with FLAG_STALE_INPUT.

The first active chain is adopted as it arrives; a later one at the tick
boundary whose samples name it (lockstep) or at the next timer tick
(realtime). A chain that does not fit the scenario is refused: every step
holds with the reason until one fits.

Every call returns what the node must do, in order: :class:`ChainVerdict`
(log an adoption or report a refusal) and :class:`ScheduledTick` (publish
``q_r(t_{k+1})`` and the status of step k). Wall time (``now``, s of a
monotonic clock) is passed in, so the schedule is testable without a clock.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from uvms_core.guidance_core import (
    FLAG_INVALID_INPUT,
    FLAG_STALE_INPUT,
    ChainConfig,
    GuidanceCore,
    GuidanceInputError,
    TickOutcome,
)
from uvms_core.lockstep import LockstepError, ReferenceBuffer, seconds, stage_stamps, step_nanoseconds


@dataclass(frozen=True)
class ChainVerdict:
    """An active chain adopted (``problem`` empty) or refused (``problem`` says why)."""

    revision: int
    scenario_name: str
    problem: str = ""


@dataclass(frozen=True)
class ScheduledTick:
    """Step k's outcome to publish; a hold reports ``episode`` (a text constant over the episode), else its message."""

    k: int
    outcome: TickOutcome
    episode: str = ""


Action = ChainVerdict | ScheduledTick


class GuidanceScheduler:
    """Guidance's inputs and the decision which step to integrate when (see the module docstring).

    Args:
        core: the guidance of the scenario's scene.
        step: Δt (s), the scenario's step; ``ticks``: N, the steps of the run.
        stale_timeout: s of wall time after which realtime inputs are stale.
        now: s of wall time at the start (the first wait for samples counts from it).
        no_chain: the reason steps hold before any active chain arrived.
    """

    def __init__(self, core: GuidanceCore, step: float, ticks: int, stale_timeout: float, now: float,
                 no_chain: str = "no active chain received") -> None:
        self.core = core
        self._step = step
        self._step_ns = step_nanoseconds(step)
        self._ticks = ticks
        self._stale_timeout = stale_timeout
        self._samples = ReferenceBuffer()
        self._refused: set[int] = set()  # stamps (ns) of refused samples: their steps hold
        self._pending: Any = None        # the newest active-chain message not adopted yet
        self._adopted_revision = 0       # of the last chain adopted or refused (0: none yet)
        self._chain_received = False
        self._chain_problem = no_chain
        self._actual: tuple[int, Sequence[str], Sequence[float]] | None = None  # (stamp ns, names, positions)
        self._actual_arrival = 0.0       # s, wall time
        self._stale_reported = False     # realtime: a hold went out since the joint states turned stale
        self._last_solved = now          # s, wall time of the last solved tick
        self._answered = -1

    # ------------------------------------------------------------------ inputs

    def offer_chain(self, msg: Any) -> list[Action]:
        """A ``uvms_msgs/ActiveChain`` arrived; the first is adopted at once."""
        self._pending, self._chain_received = msg, True
        return [self._adopt()] if self._adopted_revision == 0 else []

    def offer_sample(self, stamp_ns: int, revision: int, names: Sequence[str], positions: Sequence[float],
                     velocities: Sequence[float]) -> str:
        """A task-reference sample; the reason it is refused (its step will hold), or ``""``."""
        try:
            self._samples.add(stamp_ns, revision, names, positions, velocities)
        except LockstepError as error:
            return self.refuse_sample(stamp_ns, str(error))
        return ""

    def refuse_sample(self, stamp_ns: int, reason: str) -> str:
        """The sample stamped ``stamp_ns`` is refused for ``reason`` (its step will hold); the report."""
        self._refused.add(stamp_ns)
        return f"task reference stamped {seconds(stamp_ns):.9g} s refused: {reason}"

    def offer_joint_states(self, stamp_ns: int, names: Sequence[str], positions: Sequence[float],
                           now: float) -> None:
        """The actual joints ``q_a`` stamped ``stamp_ns``, received at wall time ``now`` (s)."""
        self._actual, self._actual_arrival, self._stale_reported = (stamp_ns, names, positions), now, False

    # ------------------------------------------------------------------ ticks

    def lockstep_tick(self, now: float) -> list[Action]:
        """Run step k once ``q_a(t_k)``, its samples and the chain of their revision are in (once per tick)."""
        if self._actual is None or not self._chain_received:
            return []
        k = self._actual[0] // self._step_ns
        if k <= self._answered or k >= self._ticks:
            return []
        stamps = stage_stamps(k, self._step_ns, self.core.method)
        if self._refused.intersection(stamps):
            return [self._run(k, now)]  # a sample of this step was refused: hold now, no valid one is coming
        revision = self._samples.revision_at(stamps[-1])
        if revision is None:
            return []  # the mission's samples are still on their way
        actions: list[Action] = []
        if revision != self._adopted_revision:
            if self._pending is None or self._pending.revision != revision:
                return []  # the chain of this revision is still on its way
            actions.append(self._adopt())
        if self._missing(k):
            return actions
        return [*actions, self._run(k, now)]

    def realtime_tick(self, now: float) -> list[Action]:
        """Timer tick at wall time ``now`` (s): solve the newest step, or hold when its inputs are stale or missing."""
        if self._actual is None:
            return []
        actions: list[Action] = [self._adopt()] if self._pending is not None else []
        k = self._actual[0] // self._step_ns
        stale = self._stale_hold(now)
        if stale is not None:
            return [*actions, stale]
        if k <= self._answered or k >= self._ticks:
            return actions
        missing = self._missing(k)
        if not missing:
            return [*actions, self._run(k, now)]
        if now - self._last_solved > self._stale_timeout:
            # The mission answers q_a(t_k) after guidance sees it: wait for its samples, up to stale_timeout.
            hold = self.core.hold(f"no task reference at t = {seconds(missing[0]):.9g} s", FLAG_STALE_INPUT)
            actions.append(ScheduledTick(k, hold, f"no task reference within stale_timeout ({self._stale_timeout} s):"
                                                  " holding"))
        return actions

    def staleness_check(self, now: float) -> list[Action]:
        """Between timer ticks: the first hold as soon as the joint states turn stale (realtime)."""
        if self._actual is None or self._stale_reported:
            return []
        stale = self._stale_hold(now)
        return [] if stale is None else [stale]

    # ------------------------------------------------------------------ internals

    def _adopt(self) -> ChainVerdict:
        """At a tick boundary: switch to the newest active chain, or hold with the reason it is refused."""
        msg, self._pending = self._pending, None
        self._adopted_revision = msg.revision
        try:
            self.core.configure(ChainConfig.from_message(msg))
        except (GuidanceInputError, LockstepError) as error:
            self.core.config = None
            self._chain_problem = f"active chain revision {msg.revision} refused: {error}"
            return ChainVerdict(msg.revision, msg.scenario_name, self._chain_problem)
        self._chain_problem = ""
        return ChainVerdict(msg.revision, msg.scenario_name)

    def _missing(self, k: int) -> list[int]:
        """Stage stamps of step k without a sample of the chain in force (none without a chain)."""
        config = self.core.config
        stamps = stage_stamps(k, self._step_ns, self.core.method)
        return self._samples.missing(stamps, config.primary, config.revision) if config else []

    def _stale_hold(self, now: float) -> ScheduledTick | None:
        """A hold of the newest step when the joint states are older than ``stale_timeout`` at ``now``."""
        if self._actual is None or now - self._actual_arrival <= self._stale_timeout:
            return None
        age = now - self._actual_arrival
        self._stale_reported = True
        hold = self.core.hold(f"joint states are {age:.3f} s old (> {self._stale_timeout} s)", FLAG_STALE_INPUT)
        return ScheduledTick(self._actual[0] // self._step_ns, hold,
                             f"joint states older than stale_timeout ({self._stale_timeout} s): holding")

    def _run(self, k: int, now: float) -> ScheduledTick:
        """Integrate step k (or hold with the reason its inputs are refused) and forget what it used."""
        assert self._actual is not None
        t_k = k * self._step_ns
        refused = sorted(self._refused.intersection(stage_stamps(k, self._step_ns, self.core.method)))
        if self.core.config is None:
            outcome = self.core.hold(self._chain_problem)
        elif refused:
            outcome = self.core.hold(f"the task reference stamped {seconds(refused[0]):.9g} s was refused",
                                     FLAG_INVALID_INPUT)
        else:
            _, names, positions = self._actual
            outcome = self.core.step(seconds(t_k), self._step, names, positions, self._samples.reference())
        self._samples.discard_before(t_k + self._step_ns)
        self._refused = {stamp for stamp in self._refused if stamp >= t_k + self._step_ns}
        self._answered = k
        self._last_solved = now
        return ScheduledTick(k, outcome)
