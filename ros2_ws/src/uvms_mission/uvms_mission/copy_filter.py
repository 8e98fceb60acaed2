"""Tell apart what a second subscription of a topic receives: copies of the first one's samples, or its own.

The recorder reads a topic with the suite's subscription and, for a foreign
publisher whose offer that subscription cannot match (volatile or best
effort), with a second subscription of its own. Every writer the first one
matches also serves the second, so the second receives copies of the suite's
samples, byte for byte the same serialised payload. :class:`CopyFilter`
matches the two by payload, as multisets (a payload sent twice is two
samples): each payload the first subscription received cancels one equal
payload of the second, whichever came first, and the second's payloads left
over once the first has had :attr:`CopyFilter.hold` s of wall time to receive
its copy are the second's own. A foreign sample equal to a suite sample the
first received within the hold is taken for its copy.
"""

from __future__ import annotations

from typing import Any, Generic, Hashable, TypeVar

Item = TypeVar("Item")


class CopyFilter(Generic[Item]):
    """Samples of the second subscription that the first did not receive, by key, after ``hold`` s."""

    def __init__(self, hold: float) -> None:
        self.hold = hold
        self._first: dict[Hashable, list[float]] = {}                # key → arrivals (s) not yet matched
        self._second: dict[Hashable, list[tuple[float, Item]]] = {}  # key → (arrival, item) not yet matched

    def first(self, key: Hashable, now: float) -> None:
        """The first subscription received sample ``key`` at ``now`` (it records it itself)."""
        if not _take_one(self._second, key):
            self._first.setdefault(key, []).append(now)

    def second(self, key: Hashable, item: Item, now: float) -> None:
        """The second subscription received sample ``key`` (``item``) at ``now``."""
        if not _take_one(self._first, key):
            self._second.setdefault(key, []).append((now, item))

    def expired(self, now: float) -> list[Item]:
        """The second subscription's samples the first has not received within ``hold`` s, in arrival
        order (taken out); first-subscription samples older than ``hold`` are forgotten."""
        cutoff = now - self.hold
        self._first = {key: kept for key, arrivals in self._first.items()
                       if (kept := [arrival for arrival in arrivals if arrival > cutoff])}
        done: list[tuple[float, Item]] = []
        for key in list(self._second):
            waiting = self._second[key]
            done += [entry for entry in waiting if entry[0] <= cutoff]
            if (kept := [entry for entry in waiting if entry[0] > cutoff]):
                self._second[key] = kept
            else:
                del self._second[key]
        return [item for _arrival, item in sorted(done, key=lambda entry: entry[0])]

    def drain(self) -> list[Item]:
        """Every waiting sample of the second subscription, in arrival order (taken out)."""
        waiting = sorted((entry for entries in self._second.values() for entry in entries), key=lambda e: e[0])
        self._second.clear()
        self._first.clear()
        return [item for _arrival, item in waiting]


def _take_one(waiting: dict[Hashable, list[Any]], key: Hashable) -> bool:
    """Take the oldest entry of ``key`` out of ``waiting`` (the other subscription's copy); False when none waits."""
    entries = waiting.get(key)
    if not entries:
        return False
    entries.pop(0)
    if not entries:
        del waiting[key]
    return True
