"""How a run that reached its end is judged: ``run complete`` or ``completed with faults``.

A run that ran to its end (lockstep: the sim's last step; realtime: the
planned duration) is *complete* only when

- no tick was held (guidance answered every tick with a solved reference,
  no ``FLAG_HOLD``) and no planned reference reached a protected value
  (``FLAG_GUARD_CROSSING``),
- the largest task error and closure residual guidance reported are within the
  scenario's ``bounds`` (``task``, ``closure``; m or rad), a non-finite or
  missing value never being within,
- and no node reported an ERROR status on ``/diagnostics`` (a foreign
  publisher on a topic a node owns, a rejected reference, a guard crossed, ...).

Otherwise it *completed with faults*, and :func:`run_faults` says which. Runs
that do not reach their end (a node died, a timeout) are failures, judged by
their runner. The exit codes are those of ``run_suite``, ``scripts/soak.py``
and the realtime runner's users.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

COMPLETE = "run complete"
COMPLETED_WITH_FAULTS = "completed with faults"
EXIT_COMPLETE = 0               # ran to its end, no fault
EXIT_FAILED = 1                 # did not run to its end (node died, timeout), or its bag is incomplete or lost messages
EXIT_BAD_INPUT = 2              # bad scenario, refused option, output folder that cannot be written
EXIT_COMPLETED_WITH_FAULTS = 5  # ran to its end with faults (not 3 or 4: the sim's own exit codes)
EXIT_FOREIGN_PUBLISHERS = 6     # refused at start: publishers it did not start on its topics (main job)
MAX_LISTED = 20                 # hold episodes and ERROR statuses listed in full; the rest are counted


@dataclass(frozen=True)
class ErrorStatus:
    """One ERROR-level ``DiagnosticStatus``: the reporting node, its message and key-values, the stamp (s)."""

    node: str
    message: str
    values: dict[str, str] = field(default_factory=dict)
    stamp: float = math.nan


@dataclass(frozen=True)
class HoldEpisode:
    """Consecutive held ticks: first and last tick time (s), how many, the first tick's reason."""

    start: float
    end: float
    ticks: int
    reason: str

    def describe(self) -> str:
        """``t = 1.23-1.5 s (28 ticks): <reason>``."""
        return f"t = {self.start:.9g}-{self.end:.9g} s ({self.ticks} ticks): {self.reason}"


def hold_episodes(ticks: Iterable[tuple[float, bool, str]]) -> list[HoldEpisode]:
    """Group (time s, held, message) of every tick, in time order, into runs of consecutive held ticks."""
    episodes: list[HoldEpisode] = []
    current: HoldEpisode | None = None
    for t, held, message in ticks:
        if held and current is not None:
            current = HoldEpisode(current.start, t, current.ticks + 1, current.reason)
        elif held:
            current = HoldEpisode(t, t, 1, message)
        elif current is not None:
            episodes.append(current)
            current = None
    if current is not None:
        episodes.append(current)
    return episodes


def holds_after_first_solve(held: Iterable[bool]) -> int:
    """Held ticks of a realtime run, in tick order, from its first solved tick on: the ticks before guidance
    first had joint states and a reference hold by design (start-up), every later hold is a fault. A run
    that never solved a tick counts every tick it held."""
    solved = False
    before = after = 0
    for is_held in held:
        solved = solved or not is_held
        after += solved and is_held
        before += not solved
    return after if solved else before


def largest(values: Iterable[float]) -> float:
    """max of ``values``; NaN when there are none, and the first non-finite value when one is not finite."""
    out = math.nan
    for value in values:
        if not math.isfinite(value):
            return value
        out = value if math.isnan(out) else max(out, value)
    return out


def within(value: float, bound: float) -> bool:
    """``value`` ≤ ``bound``; False for NaN (not measured) and inf."""
    return math.isfinite(value) and value <= bound


def run_faults(held_ticks: int, guard_crossing_ticks: int, max_task_error: float, max_closure_residual: float,
               task_bound: float, closure_bound: float, errors: Sequence[ErrorStatus]) -> list[str]:
    """Why a run that reached its end is not ``run complete``: one line per fault, empty when there is none."""
    faults = []
    if held_ticks:
        faults.append(f"{held_ticks} ticks held (FLAG_HOLD)")
    if guard_crossing_ticks:
        faults.append(f"{guard_crossing_ticks} ticks planned a reference that reaches a protected value "
                      "(FLAG_GUARD_CROSSING)")
    for name, value, bound in (("task error", max_task_error, task_bound),
                               ("closure residual", max_closure_residual, closure_bound)):
        if not within(value, bound):
            shown = "not measured" if math.isnan(value) else f"{value:.3g}"
            faults.append(f"max {name} {shown} is not within the scenario's bound {bound:g}")
    if errors:
        nodes = sorted({status.node for status in errors})
        faults.append(f"{len(errors)} ERROR statuses on /diagnostics from {', '.join(nodes)}")
    return faults


def judged(faults: Sequence[str]) -> tuple[str, int]:
    """(outcome, exit code) of a run that reached its end with ``faults`` (listed beside the outcome)."""
    return (COMPLETED_WITH_FAULTS, EXIT_COMPLETED_WITH_FAULTS) if faults else (COMPLETE, EXIT_COMPLETE)
