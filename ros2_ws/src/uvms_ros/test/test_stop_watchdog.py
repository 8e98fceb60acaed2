"""Stopping a node: signals handled on its thread, and a teardown that blocks still ends."""

from __future__ import annotations

import subprocess
import sys
import time

from uvms_ros.node_support import StopRequest

HUNG_TEARDOWN = """
import os, signal, time
from uvms_ros.node_support import StopRequest
stop = StopRequest(quiet=0.1, limit=0.2)  # a draining node: 0.2 s of drain + STOP_LIMIT
stop.install()
os.kill(os.getpid(), signal.SIGINT)   # Ctrl-C: only a request, no KeyboardInterrupt
assert stop.requested is not None and not stop.forced
print("stop requested", flush=True)
time.sleep(60)                        # a teardown that never returns
"""


def test_a_teardown_that_blocks_ends_with_every_threads_stack_on_stderr() -> None:
    # The teardown sleeps 60 s: ending before the 30-s timeout at all is the watchdog's doing.
    result = subprocess.run([sys.executable, "-c", HUNG_TEARDOWN], capture_output=True, text=True, timeout=30)
    assert "stop requested" in result.stdout, result.stderr
    assert result.returncode == 1
    assert "Timeout (0:00:05.2" in result.stderr  # stop_within: 0.2 s of drain + STOP_LIMIT 5 s
    assert "<string>" in result.stderr  # the stack of the blocked main thread, for the diagnosis


def test_a_stop_waits_for_quiet_unless_forced() -> None:
    class Node:
        idle = 0.0

        def idle_for(self) -> float:
            return self.idle

    node, stop = Node(), StopRequest(quiet=0.5, limit=60.0)
    assert not stop.done(node)          # no signal yet
    stop.requested = time.monotonic()
    assert not stop.done(node)          # asked, but messages still come
    node.idle = 0.6
    assert stop.done(node)              # quiet long enough
    node.idle, stop.forced = 0.0, True
    assert stop.done(node)              # a second Ctrl-C
    at_once = StopRequest()
    at_once.requested = time.monotonic()
    assert at_once.done(Node())         # quiet 0 (every node but the recorder): at once
