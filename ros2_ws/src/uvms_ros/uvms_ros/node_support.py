"""What every node executable of the suite shares: its ``main`` and diagnostics.

:func:`run_node` initialises rclpy, builds the node, spins it with the
executor its ``executor`` parameter names (``events``, the default:
``rclpy.experimental.EventsExecutor``, 1.6× the lockstep rate of the other
in ``scripts/bench_suite.py``; ``single_threaded``: rclpy's default executor)
until Ctrl-C or shutdown, and turns configuration errors into a one-line
fatal log and exit code 2 instead of a traceback (:func:`run_nodes`: several
nodes on one executor in one process). A node ends its own run by setting
``exit_code``; that code becomes the process's. A :class:`CountingNode`
counts what it publishes and reports the counts on ``/diagnostics`` when it
stops. Signals are handled on the node's thread (:class:`StopRequest`);
a node that must not lose what is still on its way at Ctrl-C (the recorder)
keeps spinning until it has been idle for a while. :class:`DiagnosticsReporter`
logs a problem and publishes it on ``/diagnostics``, its text bounded
(:mod:`uvms_ros.log_limits`); :class:`StartGate` holds a node's first
stream messages until their subscribers are matched.

Once the nodes are built, :func:`freeze_startup_heap` moves everything the
start-up made into Python's permanent generation: a node's heap after
start-up (numpy, Pinocchio, networkx, rclpy, the scene) is some 60 000
objects, which a full cyclic collection scans in about 90 ms on the 2-core
development machine; a realtime tick then waited behind it, and half of a
200-Hz guidance process's CPU went to the collector. Frozen, a collection
scans only what was made after start-up (a few µs per tick's garbage).
"""

from __future__ import annotations

import faulthandler
import gc
import os
import signal
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import rclpy
from ament_index_python.packages import get_package_share_directory
from builtin_interfaces.msg import Time as TimeMessage
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.signals import SignalHandlerOptions

from uvms_ros import topics
from uvms_ros.log_limits import MAX_LOG_CHARS, MAX_STATUS_CHARS, LogThrottle, truncate
from uvms_ros.parameters import NodeConfigurationError, declare

EXIT_BAD_CONFIGURATION = 2
SPIN_TIMEOUT = 0.1  # s an idle spin waits before checking for shutdown


EXECUTORS: dict[str, Callable[[], Executor]] = {"events": EventsExecutor, "single_threaded": SingleThreadedExecutor}


STOP_LIMIT = 5.0  # s a node may take to tear down once it stops spinning
# s a stopping process waits at most for every reliable reader to acknowledge what its publishers
# wrote (the counts last): a sample a reader lost is sent again only while its writer lives. With
# the suite's DDS profile readers acknowledge within one 50-ms heartbeat; a reader that died is
# waited for until this runs out.
ACKNOWLEDGEMENT_WAIT = 1.5
# Fast DDS reads its XML profiles from the file this variable names (rmw_fastrtps; Fast DDS 2.x).
DDS_PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def use_suite_dds_profile() -> None:
    """Point Fast DDS at the suite's profile (``share/uvms_ros/config/fastdds.xml``), unless set.

    Must run before ``rclpy.init``. The profile shortens a reliable writer's
    heartbeat period from 3 s to 50 ms (the file says why); a profile file the
    environment already names is left as it is.
    """
    if DDS_PROFILE_VARIABLE not in os.environ:
        os.environ[DDS_PROFILE_VARIABLE] = str(
            Path(get_package_share_directory("uvms_ros")) / "config" / "fastdds.xml")


class StopRequest:
    """Ctrl-C (SIGINT) and SIGTERM, handled on the node's own thread.

    rclpy is initialised without its signal handlers: they shut the context down
    from another thread while the node may be inside a take or a publish, and a
    stop in about 70 then hung in teardown. Here a signal only asks to stop;
    :func:`run_node` leaves its spin loop, then shuts down itself. A node given
    ``quiet`` > 0 (the recorder) first keeps spinning until it has been idle that
    long (``idle_for()`` of the node: seconds since it last received a message),
    at most ``limit`` s. A second signal stops at once. From the first signal on,
    :mod:`faulthandler` guards the rest: a process still alive :attr:`stop_within`
    s later (:data:`STOP_LIMIT`, plus ``limit`` for a draining node) dumps every
    thread's stack on stderr and exits 1 (it needs no GIL, so it also ends a
    teardown blocked in C).
    """

    def __init__(self, quiet: float = 0.0, limit: float = 10.0) -> None:
        self.quiet, self.limit = quiet, limit
        self.requested: float | None = None  # monotonic time of the first signal
        self.forced = False

    def install(self) -> None:
        """Catch SIGINT and SIGTERM (before ``rclpy.init``, which must not install its own handlers)."""
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._on_signal)

    def _on_signal(self, signum: int, frame: Any) -> None:
        if self.requested is None:
            self.requested = time.monotonic()
            faulthandler.dump_traceback_later(self.stop_within, exit=True)
        else:
            self.forced = True

    @property
    def stop_within(self) -> float:
        """Seconds from the first signal to the process's end, at most: the drain, then teardown."""
        return (self.limit if self.quiet > 0.0 else 0.0) + STOP_LIMIT

    def done(self, node: Any) -> bool:
        """True when the node may stop spinning: a stop was asked and, with ``quiet``, the node
        is idle (or the stop was forced, or ``limit`` passed)."""
        if self.requested is None:
            return False
        return (self.quiet <= 0.0 or self.forced or node.idle_for() >= self.quiet
                or time.monotonic() - self.requested > self.limit)


def freeze_startup_heap() -> None:
    """Collect the start-up garbage, then exempt every object alive from later cyclic collections
    (``gc.freeze``): the collector's pauses then scale with what the run allocates, not with the
    libraries and the scene a process loaded."""
    gc.collect()
    gc.freeze()


def run_node(
    make_node: Callable[[], Node],
    logger_name: str,
    configuration_errors: tuple[type[Exception], ...],
    args: list[str] | None = None,
    stop: StopRequest | None = None,
) -> None:
    """Spin the node built by ``make_node`` until Ctrl-C, SIGTERM or the node ends its run (``exit_code``).

    ``stop`` (default: stop at once) says how a signal ends the node (:class:`StopRequest`).
    """
    run_nodes([make_node], logger_name, configuration_errors, args, stop)


def run_nodes(
    make_nodes: Sequence[Callable[[], Node]],
    logger_name: str,
    configuration_errors: tuple[type[Exception], ...],
    args: list[str] | None = None,
    stop: StopRequest | None = None,
    connect: Callable[[list[Node]], None] | None = None,
) -> None:
    """Build the nodes in order and spin them on one executor in this process (:func:`run_node`'s loop).

    ``connect``, when given, is called with the built nodes before they spin
    (a configuration error it raises ends the process like a bad parameter).

    The nodes' ``executor`` parameters must agree. The process ends on a signal
    (:class:`StopRequest`), when a node shuts the context down, or when a node
    ends its run by setting ``exit_code``; then every :class:`CountingNode`
    reports what it published, and the process's exit code is the first
    non-zero ``exit_code`` of the nodes, in build order.
    """
    stop = stop or StopRequest()
    stop.install()
    use_suite_dds_profile()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes: list[Node] = []
    try:
        for make_node in make_nodes:
            nodes.append(make_node())
        names = {node.get_name(): declare(node, "executor", "events", "executor spinning every node of the process "
                                          "(they must agree): events (rclpy's EventsExecutor) | single_threaded "
                                          "(rclpy's SingleThreadedExecutor)") for node in nodes}
        unknown = {name: value for name, value in names.items() if value not in EXECUTORS}
        if unknown:
            raise NodeConfigurationError(f"executor must be one of {sorted(EXECUTORS)}, got {unknown}")
        if len(set(names.values())) > 1:
            raise NodeConfigurationError(f"nodes of one process share one executor, got {names}")
        if connect is not None:
            connect(nodes)
        freeze_startup_heap()
    except (*configuration_errors, NodeConfigurationError, ParameterException) as error:
        for node in nodes:
            node.destroy_node()
        rclpy.logging.get_logger(logger_name).fatal(f"bad parameters: {error}")
        rclpy.try_shutdown()
        raise SystemExit(EXIT_BAD_CONFIGURATION) from None
    executor = EXECUTORS[names[nodes[0].get_name()]]()
    for node in nodes:
        executor.add_node(node)
    context = nodes[0].context

    def running() -> bool:
        """False once the nodes should stop spinning (checked after every callback, so kept cheap)."""
        if stop.requested is not None and all(stop.done(node) for node in nodes):
            return False
        return context.ok() and all(getattr(node, "exit_code", None) is None for node in nodes)

    try:
        # spin_once in a loop rather than spin(): EventsExecutor.spin() never returns after shutdown here.
        while running():
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
    except ExternalShutdownException:
        pass
    finally:
        if stop.requested is None:  # a node ended its own run: the teardown gets STOP_LIMIT
            faulthandler.dump_traceback_later(STOP_LIMIT, exit=True)
        if rclpy.ok(context=context):
            counting = [node for node in nodes if isinstance(node, CountingNode)]
            for node in counting:
                node.report_published()
            deadline = time.monotonic() + ACKNOWLEDGEMENT_WAIT
            for node in counting:
                node.wait_for_acknowledgement(deadline)
        exit_code = next((code for code in (getattr(node, "exit_code", None) for node in nodes) if code), 0)
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
    if exit_code:
        raise SystemExit(exit_code)


class DiagnosticsReporter:
    """Log a problem of ``node`` and publish it on ``/diagnostics``.

    Each array is stamped with :attr:`stamp`, by default the node's clock: the
    run's sim time on ``use_sim_time``, the clock of a realtime run otherwise.
    The node that owns the sim clock sets it to its tick time, so that every
    node of one run stamps its diagnostics on one time base.
    """

    OK = DiagnosticStatus.OK
    WARN = DiagnosticStatus.WARN
    ERROR = DiagnosticStatus.ERROR

    def __init__(self, node: Node, component: str) -> None:
        self._node = node
        self._name = f"{node.get_name()}: {component}"
        self.publisher = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, topics.stream_qos())
        self.topic = self.publisher.topic_name
        self.gate: StartGate | None = None  # when set, statuses wait with the node's other first messages
        self.stamp: Callable[[], TimeMessage] = lambda: node.get_clock().now().to_msg()
        self._throttle = LogThrottle()

    def report(self, level: bytes, message: str, values: dict[str, str] | None = None) -> None:
        """Publish one status (with ``values`` as key-value pairs); WARN and ERROR are also logged.

        Text is bounded (:mod:`uvms_ros.log_limits`): the status's message and
        values are truncated, the log line more, and WARN and ERROR lines are
        rate-limited per level (the next line logged counts those held back).
        """
        message = truncate(message, MAX_STATUS_CHARS)
        if level in (self.ERROR, self.WARN):
            admitted, held = self._throttle.admit(level)
            if admitted:
                line = truncate(message, MAX_LOG_CHARS) + (f" [{held} more lines of this level not logged; "
                                                            f"{self.topic} has them]" if held else "")
                # One call site per severity: rclpy refuses a call site whose severity changes.
                if level == self.ERROR:
                    self._node.get_logger().error(line)
                else:
                    self._node.get_logger().warning(line)
        pairs = [KeyValue(key=truncate(key, MAX_STATUS_CHARS), value=truncate(value, MAX_STATUS_CHARS))
                 for key, value in (values or {}).items()]
        diagnostics = DiagnosticArray(status=[DiagnosticStatus(level=level, name=self._name, message=message,
                                                               values=pairs)])
        diagnostics.header.stamp = self.stamp()
        if self.gate is not None:
            self.gate.publish(self.publisher, diagnostics)
        else:
            self.publisher.publish(diagnostics)


class CountingNode(Node):
    """A node that counts the messages it publishes per topic and reports the counts when it stops.

    The bag's count check against the publishers (``run_suite``'s summary:
    recorded = published on every topic, after a clean stop) rests on these
    counts. Every publisher the node creates counts its successful
    ``publish`` calls; :func:`run_nodes` calls :meth:`report_published` once
    the node stops spinning, while the context is still up, and the node's
    :attr:`diagnostics` carries them as one OK status whose values are
    ``topic → count`` (that status counted on ``/diagnostics``). A node that
    ends its own run sets :attr:`exit_code` (None while it runs).

    ``node_options`` go to rclpy's ``Node``; the suite's nodes pass ``cli_args``,
    the ROS arguments of this node only (``--ros-args --params-file ...``), as a
    process hosting several nodes gives them (:mod:`uvms_bringup.suite_container`).
    """

    PUBLISHED = "published counts"  # the message of the status carrying the counts
    published: dict[str, int] | None = None  # None while rclpy's Node sets up its own (parameter events)

    def __init__(self, node_name: str, component: str, **node_options: Any) -> None:
        super().__init__(node_name, **node_options)
        self.published = {}
        self._counted: list[Publisher] = []
        self.exit_code: int | None = None
        self.diagnostics = DiagnosticsReporter(self, component)

    def create_publisher(self, msg_type: Any, topic: str, qos_profile: Any, **options: Any) -> Publisher:
        """``Node.create_publisher``, counting each message its ``publish`` sent."""
        publisher = super().create_publisher(msg_type, topic, qos_profile, **options)
        if self.published is None:
            return publisher
        publish, name, published = publisher.publish, publisher.topic_name, self.published
        published.setdefault(name, 0)

        def counted_publish(message: Any) -> None:
            publish(message)
            published[name] += 1

        publisher.publish = counted_publish
        self._counted.append(publisher)
        return publisher

    def wait_for_acknowledgement(self, deadline: float) -> bool:
        """Block until every reliable reader acknowledged all this node's publishers wrote, or until
        ``deadline`` (``time.monotonic()`` s); True when all were acknowledged."""
        return all([publisher.wait_for_all_acked(Duration(seconds=max(0.0, deadline - time.monotonic())))
                    for publisher in self._counted])

    def report_published(self) -> None:
        """Publish the counts (this status included) on ``/diagnostics``.

        :func:`run_nodes` then waits up to :data:`ACKNOWLEDGEMENT_WAIT` s for
        every reader to acknowledge them (:meth:`wait_for_acknowledgement`).
        """
        counts = dict(self.published)
        counts[self.diagnostics.topic] = counts.get(self.diagnostics.topic, 0) + 1
        self.diagnostics.report(DiagnosticsReporter.OK, self.PUBLISHED, {t: str(n) for t, n in counts.items()})


class StartGate:
    """Hold a node's stream messages until every publisher has matched the subscriptions it expects.

    Live readers of the suite's streams are volatile: a message reaches only
    the subscriptions matched when it is written. At the start of a run,
    discovery may match a late subscriber a second after the first ticks went
    out; a volatile one would never receive them (the recorder, transient_local,
    would fetch them from the writer's history). The gate queues the
    messages given to :meth:`publish`, in order, until each publisher of
    ``expected`` has matched at least its count of subscriptions, then sends
    them and stays open for the rest of the run (a subscriber leaving later
    does not stop the node). While closed it polls every ``poll_period`` s and
    logs once, after ``warn_after`` s of wall time, which counts are missing.
    ``on_open`` is called once the gate opens (at once when nothing is expected):
    an observer makes its input subscriptions there, so that a run which waits
    for its subscriptions (the sim's ``expected_subscribers``) waits for its
    recorder match too.
    """

    def __init__(self, node: Node, expected: Sequence[tuple[Publisher, int]], poll_period: float = 0.01,
                 warn_after: float = 5.0, on_open: Callable[[], None] | None = None) -> None:
        self._node = node
        self._expected = [(publisher, count) for publisher, count in expected if count > 0]
        self._queue: list[tuple[Publisher, Any]] = []
        self._created = time.monotonic()
        self._warn_after = warn_after
        self._warned = False
        self._open = not self._expected
        self._on_open = on_open
        # Wall-time polling: under use_sim_time a node timer would wait for /clock, which waits for this gate.
        self._timer = None if self._open else node.create_timer(poll_period, self._poll,
                                                                clock=Clock(clock_type=ClockType.STEADY_TIME))
        if self._open and on_open is not None:
            on_open()

    @property
    def is_open(self) -> bool:
        """True once every expected subscription was matched."""
        return self._open

    def missing(self) -> list[str]:
        """``topic: matched/expected`` for every publisher still short of its subscriptions."""
        return [f"{publisher.topic_name}: {publisher.get_subscription_count()}/{count}"
                for publisher, count in self._expected if publisher.get_subscription_count() < count]

    def publish(self, publisher: Publisher, message: Any) -> None:
        """Publish ``message`` now when the gate is open, else queue it (sent in order on opening)."""
        if self._open:
            publisher.publish(message)
        else:
            self._queue.append((publisher, message))

    def _poll(self) -> None:
        missing = self.missing()
        if missing:
            if not self._warned and time.monotonic() - self._created > self._warn_after:
                self._warned = True
                self._node.get_logger().warning(f"holding stream messages until subscribers match: {missing}")
            return
        self._open = True
        self._timer.cancel()
        queued, self._queue = self._queue, []
        for publisher, message in queued:
            publisher.publish(message)
        if self._on_open is not None:
            self._on_open()
