"""Bounded diagnostic text: every status and log line truncated, WARN and ERROR log lines rate-limited.

A status message or value is cut to :data:`MAX_STATUS_CHARS`, a log line to
:data:`MAX_LOG_CHARS`, each saying how long it was. A node logs at most
:data:`LOG_BURST` WARN or ERROR lines per :data:`LOG_WINDOW` s (each level
on its own); the lines held back are counted, and the next line logged says
how many. Nothing is lost from the record: every status still goes out on
``/diagnostics`` (and into the bag), truncated only.
"""

from __future__ import annotations

import time
from typing import Callable, Hashable

MAX_LOG_CHARS = 300
"""Characters of one WARN or ERROR log line."""
MAX_STATUS_CHARS = 1000
"""Characters of one ``/diagnostics`` status message or value."""
LOG_BURST = 10
"""WARN (or ERROR) lines a node logs per :data:`LOG_WINDOW`."""
LOG_WINDOW = 1.0
"""s of the rate limit's window."""


def truncate(text: str, limit: int) -> str:
    """``text`` of at most ``limit`` characters; a cut one ends with ``… (cut, N chars in all)``."""
    if len(text) <= limit:
        return text
    suffix = f"… (cut, {len(text)} chars in all)"
    return (text[:max(0, limit - len(suffix))] + suffix)[:limit]


class LogThrottle:
    """At most ``burst`` log lines per ``window`` s for each key (a level), counting those held back."""

    def __init__(self, burst: int = LOG_BURST, window: float = LOG_WINDOW,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._burst, self._window, self._clock = burst, window, clock
        self._windows: dict[Hashable, tuple[float, int]] = {}  # key → (start of its window, lines logged in it)
        self._held: dict[Hashable, int] = {}

    def admit(self, key: Hashable) -> tuple[bool, int]:
        """``(log it, lines held back since the last one logged)`` for one line of ``key``."""
        now = self._clock()
        start, count = self._windows.get(key, (now, 0))
        if now - start >= self._window:
            start, count = now, 0
        if count >= self._burst:
            self._windows[key] = (start, count)
            self._held[key] = self._held.get(key, 0) + 1
            return False, 0
        self._windows[key] = (start, count + 1)
        return True, self._held.pop(key, 0)
