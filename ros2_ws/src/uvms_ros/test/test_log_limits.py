"""Bounded diagnostic text (uvms_ros.log_limits and DiagnosticsReporter): truncated, rate-limited, counted."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from builtin_interfaces.msg import Time

from uvms_ros.log_limits import LOG_BURST, MAX_LOG_CHARS, MAX_STATUS_CHARS, LogThrottle, truncate
from uvms_ros.node_support import DiagnosticsReporter


def test_truncate_keeps_short_text_and_says_how_long_a_cut_one_was() -> None:
    assert truncate("short", 300) == "short"
    text = "x" * 15_900_000
    cut = truncate(text, MAX_LOG_CHARS)
    assert len(cut) == MAX_LOG_CHARS and cut.endswith("… (cut, 15900000 chars in all)") and cut.startswith("xxx")
    assert len(truncate(text, 10)) == 10


def test_the_throttle_admits_a_burst_per_window_and_counts_the_rest() -> None:
    now = [0.0]
    throttle = LogThrottle(burst=3, window=1.0, clock=lambda: now[0])
    assert [throttle.admit("warn")[0] for _ in range(5)] == [True, True, True, False, False]
    assert throttle.admit("error") == (True, 0)          # each level on its own
    now[0] = 1.0
    assert throttle.admit("warn") == (True, 2)           # the next line logged counts the two held back
    assert throttle.admit("warn") == (True, 0)


class _Logger:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, line: str) -> None:
        self.lines.append(line)

    error = warning


def test_the_reporter_publishes_every_status_truncated_and_logs_a_bounded_number_of_lines() -> None:
    logger, published = _Logger(), []
    node: Any = SimpleNamespace(get_logger=lambda: logger)
    reporter = object.__new__(DiagnosticsReporter)  # no rclpy node: only the text handling is exercised
    reporter._node, reporter._name, reporter.gate, reporter.topic = node, "node: part", None, "/diagnostics"
    reporter.publisher = SimpleNamespace(publish=published.append)
    reporter.stamp = Time
    reporter._throttle = LogThrottle(clock=lambda: 0.0)
    huge = "unknown obstacles " + "['o1', " * 2_000_000
    for _ in range(30):
        reporter.report(DiagnosticsReporter.WARN, huge, {"names": huge})
    assert len(published) == 30
    for array in published:
        status = array.status[0]
        assert len(status.message) == MAX_STATUS_CHARS and status.message.startswith("unknown obstacles")
        assert len(status.values[0].value) == MAX_STATUS_CHARS
    assert len(logger.lines) == LOG_BURST and all(len(line) == MAX_LOG_CHARS for line in logger.lines)
