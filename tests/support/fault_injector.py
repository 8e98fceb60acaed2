r"""Fault injector: a small rclpy node that relays one topic to another and corrupts chosen messages.

Run as a process (the node executables under test read its output through a
ROS remapping, e.g. guidance with ``-r /uvms/joint_states:=/uvms/joint_states_faulty``)::

    python tests/support/fault_injector.py --type sensor_msgs/msg/JointState \
        --input /uvms/joint_states --output /uvms/joint_states_faulty \
        --fault nan --at 50 --index 4 --wait-subscribers 1 --report /tmp/report.json

Messages are counted from 0 in the order they arrive on ``--input`` (with
``--count-after-match``, from the first one after the output's subscribers
matched: the messages queued before are released in a burst, which a
best-effort reader with a short queue may not keep whole); the fault applies
to the messages ``--at`` lists (comma-separated) and to every message from
``--from`` on. Faults:

==============  =====================================================================
drop            the message is not relayed
delay           relayed ``--delay`` s of wall time later (order kept)
duplicate       relayed twice
reorder         held back and relayed right after the next message (or after ``--delay``
                s when no next message comes, so a lockstep peer is not starved)
nan, inf        ``--field[--index]`` set to NaN / +inf
out_of_range    ``--field[--index]`` set to ``--value``
wrong_names     ``--field[--index]`` (a string array, default ``name``) renamed ``--value``
wrong_length    the last element of ``--field`` removed
stale           the stamp (``header.stamp``, or ``clock`` of rosgraph_msgs/Clock) set to that of
                the last message relayed before the fault first applied (a frozen clock)
jump            the stamp moved by ``--value`` s
==============  =====================================================================

Until ``--wait-subscribers`` subscriptions match the output, messages are
queued (like the suite's start gate), so none is lost to discovery. On
shutdown (SIGINT/SIGTERM) it writes ``--report`` (JSON: messages received and
relayed, faults injected by class, the indices and stamps faulted) and prints
it as one line.
"""

from __future__ import annotations

import argparse
import copy
import importlib
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from uvms_ros.node_support import StopRequest

FAULTS = ("drop", "delay", "duplicate", "reorder", "nan", "inf", "out_of_range", "wrong_names", "wrong_length",
          "stale", "jump")
NANOSECONDS = 1_000_000_000


def message_class(type_name: str) -> type:
    """Import ``pkg/msg/Type`` and return the message class."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def _stamp_owner(msg: Any) -> tuple[Any, str]:
    """The object and attribute holding the message's time: ``clock`` (Clock) or ``header.stamp``."""
    if hasattr(msg, "clock"):
        return msg, "clock"
    return msg.header, "stamp"


def stamp_ns(msg: Any) -> int:
    """The message's time in ns: its ``clock`` (Clock) or its ``header.stamp``."""
    owner, attribute = _stamp_owner(msg)
    stamp = getattr(owner, attribute)
    return stamp.sec * NANOSECONDS + stamp.nanosec


def set_stamp_ns(msg: Any, value: int) -> None:
    """Set the message's time (``clock`` or ``header.stamp``) to ``value`` ns, clamped at 0."""
    owner, attribute = _stamp_owner(msg)
    stamp = getattr(owner, attribute)
    stamp.sec, stamp.nanosec = divmod(max(0, int(value)), NANOSECONDS)


def corrupt(msg: Any, fault: str, field: str, index: int, value: str, frozen_stamp: int | None) -> Any:
    """A corrupted copy of ``msg`` for the value faults (``nan`` … ``jump``)."""
    out = copy.deepcopy(msg)
    if fault in ("nan", "inf", "out_of_range"):
        values = list(getattr(out, field))
        values[index] = {"nan": math.nan, "inf": math.inf}.get(fault, float(value) if fault == "out_of_range" else 0.0)
        setattr(out, field, values)
    elif fault == "wrong_names":
        names = list(getattr(out, field))
        names[index] = value
        setattr(out, field, names)
    elif fault == "wrong_length":
        setattr(out, field, list(getattr(out, field))[:-1])
    elif fault == "stale":
        set_stamp_ns(out, frozen_stamp if frozen_stamp is not None else 0)
    elif fault == "jump":
        set_stamp_ns(out, stamp_ns(out) + round(float(value) * NANOSECONDS))
    return out


class FaultInjector(Node):
    """Relay ``input`` → ``output`` with the configured fault; counts everything it does."""

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__(args.name)
        self._args = args
        self._at = {int(i) for i in args.at.split(",") if i.strip()} if args.at else set()
        self._from = args.from_index
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1 if args.latched else 1000,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if args.latched else DurabilityPolicy.VOLATILE)
        kind = message_class(args.type)
        self._publisher = self.create_publisher(kind, args.output, qos)
        self.create_subscription(kind, args.input, self._on_message, qos)
        self._open = args.wait_subscribers <= 0
        self._queue: list[Any] = []            # waiting for the output's subscribers
        self._delayed: list[tuple[float, Any]] = []  # (release wall time, message)
        self._held: tuple[float, Any] | None = None  # reorder: the message held back
        self._last_stamp: int | None = None     # of the last message relayed unfaulted
        self._frozen: int | None = None
        self.received = 0
        self._counted = 0  # messages counted for --at / --from
        self.relayed = 0
        self.injected: dict[str, int] = {}
        self.faulted: list[dict[str, Any]] = []
        self.create_timer(0.002, self._poll, clock=Clock(clock_type=ClockType.STEADY_TIME))

    # ------------------------------------------------------------------ relay
    def _send(self, msg: Any) -> None:
        if not self._open:
            self._queue.append(msg)
            return
        self._publisher.publish(msg)
        self.relayed += 1

    def _poll(self) -> None:
        if not self._open and self._publisher.get_subscription_count() >= self._args.wait_subscribers:
            self._open = True
            queued, self._queue = self._queue, []
            for msg in queued:
                self._send(msg)
        now = time.monotonic()
        while self._delayed and self._delayed[0][0] <= now:
            self._send(self._delayed.pop(0)[1])
        if self._held is not None and self._held[0] <= now:
            self._send(self._held[1])
            self._held = None

    def _selected(self, index: int) -> bool:
        return index in self._at or (self._from is not None and index >= self._from)

    def _on_message(self, msg: Any) -> None:
        self.received += 1
        if self._args.count_after_match and not self._open:
            fault = None  # before the output is matched: relayed (queued), not counted
        else:
            index, self._counted = self._counted, self._counted + 1
            fault = self._args.fault if self._selected(index) else None
        if fault is None:
            self._relay(msg)
            try:
                self._last_stamp = stamp_ns(msg)
            except AttributeError:
                pass
            return
        self.injected[fault] = self.injected.get(fault, 0) + 1
        record: dict[str, Any] = {"index": index, "fault": fault}
        try:
            record["stamp_ns"] = stamp_ns(msg)
        except AttributeError:
            pass
        self.faulted.append(record)
        print(f"fault_injector: {fault} on message {index} of {self._args.input}", flush=True)
        if fault == "drop":
            return
        if fault == "delay":
            self._delayed.append((time.monotonic() + self._args.delay, msg))
            return
        if fault == "duplicate":
            self._relay(msg)
            self._relay(msg)
            return
        if fault == "reorder":
            self._release_held()
            self._held = (time.monotonic() + self._args.delay, msg)
            return
        if fault == "stale" and self._frozen is None:
            self._frozen = self._last_stamp if self._last_stamp is not None else 0
        self._relay(corrupt(msg, fault, self._args.field, self._args.index, self._args.value, self._frozen))

    def _relay(self, msg: Any) -> None:
        """Relay in order behind delayed messages; a held (reordered) message goes right after this one."""
        if self._delayed:
            self._delayed.append((self._delayed[-1][0], msg))
            return
        self._send(msg)
        self._release_held()

    def _release_held(self) -> None:
        if self._held is not None:
            held, self._held = self._held[1], None
            self._send(held)

    def report(self) -> dict[str, Any]:
        """Its topics and fault; messages received, relayed, injected by fault, faulted and still pending."""
        return {"input": self._args.input, "output": self._args.output, "fault": self._args.fault,
                "received": self.received, "relayed": self.relayed, "injected": self.injected,
                "faulted": self.faulted, "pending": len(self._queue) + len(self._delayed) + (self._held is not None)}


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The command-line options, with the ``--field`` and ``--value`` defaults of the ``--fault`` filled in."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--type", required=True, help="message type, pkg/msg/Type")
    parser.add_argument("--input", required=True, help="topic read")
    parser.add_argument("--output", required=True, help="topic written")
    parser.add_argument("--fault", choices=FAULTS, required=True)
    parser.add_argument("--at", default="", help="comma-separated message indices (from 0) to fault")
    parser.add_argument("--from", dest="from_index", type=int, default=None, help="fault every message from this index")
    parser.add_argument("--field", default=None, help="array field the value faults change (position / name)")
    parser.add_argument("--index", type=int, default=0, help="element of --field to change")
    parser.add_argument("--value", default="", help="out_of_range value, wrong name, or jump in s")
    parser.add_argument("--delay", type=float, default=0.5, help="s: delay fault, and reorder's longest hold")
    parser.add_argument("--latched", action="store_true", help="reliable + transient_local depth 1 (latched topics)")
    parser.add_argument("--wait-subscribers", type=int, default=1, help="output subscriptions to wait for")
    parser.add_argument("--count-after-match", action="store_true",
                        help="count messages for --at/--from from the first one after the output matched")
    parser.add_argument("--report", type=Path, default=None, help="JSON report written on shutdown")
    parser.add_argument("--name", default="fault_injector", help="node name")
    args = parser.parse_args(argv)
    if args.field is None:
        args.field = "name" if args.fault == "wrong_names" else "position"
    if args.fault == "wrong_names" and not args.value:
        args.value = "not_a_joint"
    if not args.at and args.from_index is None:
        parser.error("say which messages to fault: --at and/or --from")
    return args


def main(argv: list[str] | None = None) -> int:
    """Relay and corrupt until Ctrl-C or SIGTERM, then print (and optionally write) the JSON report; 0."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    stop = StopRequest()  # Ctrl-C and SIGTERM handled on this thread, as the suite's nodes do
    stop.install()
    rclpy.init(args=["--ros-args", "--disable-rosout-logs"], signal_handler_options=SignalHandlerOptions.NO)
    node = FaultInjector(args)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not stop.done(node):
            executor.spin_once(timeout_sec=0.05)
    finally:
        report = node.report()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    text = json.dumps(report)
    if args.report is not None:
        args.report.write_text(text + "\n")
    print(f"fault_injector report: {text}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
