"""Run the realtime chain without hardware and record it: mission + guidance + bridge + fake controller.

:func:`run_realtime` starts the four executables from the installed
workspace as separate processes (mission and guidance with
``use_sim_time: false``, guidance in ``mode: realtime`` at ``rate`` Hz), a
probe node in this process that records, with their monotonic arrival times,
``/uvms/guidance_status``, ``/uvms/joint_states`` and
``/uvms/reference_joint_states``, and every ERROR status on ``/diagnostics``; optionally it cuts the fake controller's
feedback (``fake_controller/stop``) at a given time after the first tick,
optionally kills the bridge (SIGKILL) at a given time and starts it again,
optionally routes one input of one process through a relay process (a fault
injector: :class:`Relay`), and stops everything (SIGINT) at the end. :meth:`RunRecord.judge` judges the
run as the main job's (:mod:`uvms_core.outcome`: no held tick after the first solved one, errors within
the scenario's bounds, no ERROR status). Used by ``tests/system`` and ``scripts/bench_realtime.py``;
needs the environment of ``scripts/env.sh``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator, Protocol, Sequence

import numpy as np

from uvms_core.messages import FLAG_HOLD, FLAG_STALE_INPUT
from uvms_core.outcome import ErrorStatus, holds_after_first_solve, judged, largest, run_faults
from uvms_ros.domains import private_domain

if TYPE_CHECKING:
    from rclpy.node import Node

SEQUENCED_TOPIC = "/uvms/joint_states_sequenced"


@dataclass
class Status:
    """One GuidanceStatus as received: arrival (monotonic s), stamp (ns), flags, task error, message,
    closure residual (m or rad), and when its writer published it (``sent``, s of the system clock: the
    DDS source timestamp)."""

    arrival: float
    stamp_ns: int
    flags: int
    task_error: float
    message: str
    closure_residual: float = 0.0
    sent: float = 0.0


@dataclass
class ReceivedJointState:
    """One JointState as received: arrival (monotonic s), stamp (ns), names, positions, velocities, and
    when its writer published it (``sent``, s of the system clock: the DDS source timestamp)."""

    arrival: float
    stamp_ns: int
    names: list[str]
    positions: list[float]
    velocities: list[float]
    sent: float = 0.0


@dataclass
class RunRecord:
    """What the probe saw, plus the processes' output."""

    statuses: list[Status] = field(default_factory=list)
    actual: list[ReceivedJointState] = field(default_factory=list)
    references: list[ReceivedJointState] = field(default_factory=list)
    guidance_input: list[ReceivedJointState] = field(default_factory=list)   # the sequenced q_a guidance reads (if any)
    stop_time: float | None = None       # monotonic s when the feedback was cut
    restart_time: float | None = None    # monotonic s when the bridge was killed and started again
    outputs: dict[str, str] = field(default_factory=dict)
    return_codes: dict[str, int | None] = field(default_factory=dict)
    errors: list[ErrorStatus] = field(default_factory=list)              # ERROR statuses on /diagnostics

    def judge(self, task_bound: float, closure_bound: float) -> tuple[str, int, list[str]]:
        """(outcome, exit code, faults) of the run by :mod:`uvms_core.outcome`, from the statuses as they
        arrived: holds from guidance's first solved tick on, the largest errors of the solved ticks, the
        ERROR statuses. ``run complete`` (0) or ``completed with faults`` (5)."""
        solved = [s for s in self.statuses if not s.flags & FLAG_HOLD]
        faults = run_faults(holds_after_first_solve(bool(s.flags & FLAG_HOLD) for s in self.statuses), 0,
                            largest(s.task_error for s in solved), largest(s.closure_residual for s in solved),
                            task_bound, closure_bound, self.errors)
        return (*judged(faults), faults)

    def first_hold_after(self, t: float, flags: int = FLAG_HOLD | FLAG_STALE_INPUT) -> Status | None:
        """The first status arriving after ``t`` with all of ``flags``."""
        return next((s for s in self.statuses if s.arrival > t and s.flags & flags == flags), None)

    def periods(self, samples: Sequence[Status | ReceivedJointState], start: float, end: float) -> np.ndarray:
        """Publication intervals (s) of the samples arriving in [start, end]: the differences of their
        source timestamps, so the publisher's period, not the probe's (whose own thread may take a
        sample late when several streams arrive at once)."""
        return np.diff(np.array([s.sent for s in samples if start <= s.arrival <= end]))


def _install() -> Path:
    root = Path(os.environ.get("UVMS_ROOT", Path(__file__).resolve().parents[4]))
    return root / "ros2_ws" / "install"


def executable(package: str, name: str) -> str:
    """Path of an installed executable ``install/<package>/lib/<package>/<name>``."""
    return str(_install() / package / "lib" / package / name)


def share(package: str, relative: str) -> str:
    """Path of an installed data file ``install/<package>/share/<package>/<relative>``."""
    return str(_install() / package / "share" / package / relative)


class RunOperator(Protocol):
    """Someone acting on a realtime run from the probe's node (sending goals, calling services)."""

    def attach(self, node: Node) -> None:
        """Make clients and subscriptions on the probe ``node`` (before it spins, in its own thread)."""

    def act(self, first_tick: float) -> None:
        """Act on the run; ``first_tick``: the first q_a's arrival (monotonic s). Runs in the caller's
        thread while the probe spins; the run lasts its ``duration`` from ``first_tick`` in all."""


@dataclass
class Relay:
    """``reader`` (``mission``, ``guidance``, ``bridge`` or ``fake_controller``) reads ``topic`` from ``output``,
    which the process ``command`` publishes from ``topic`` (a fault injector, say), as node ``node``.

    A relayed suite topic that the reader takes only from its owner (:mod:`uvms_ros.authority`)
    has the relay named as that owner (``-p <topic>_owner:=<node>``)."""

    reader: str
    topic: str
    output: str
    command: list[str]
    node: str = "fault_injector"


def stop_process(process: subprocess.Popen[str], timeout: float = 15.0) -> None:
    """Wait up to ``timeout`` s for ``process`` to end (after its SIGINT), then kill it."""
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


@contextmanager
def listening_probe(name: str, subscribe: Callable[[Node], None], domain_id: int | None = None) -> Iterator[Node]:
    """A node ``name`` of its own on ROS domain ``domain_id`` (default: one reserved for the block,
    :func:`uvms_ros.domains.private_domain`) with localhost discovery, to listen to a run: ``subscribe(node)``
    makes its subscriptions, then it spins in a background thread (rclpy's ``EventsExecutor``, whose
    callback costs a fraction of the ``SingleThreadedExecutor``'s: a probe of five 500-Hz streams would
    otherwise take half a core of the machine it measures).

    Processes started inside the block inherit the domain (``ROS_DOMAIN_ID``). On exit the node, its
    context and the thread end, and ``ROS_DOMAIN_ID`` is as it was before.
    """
    import rclpy
    from rclpy.experimental import EventsExecutor

    with private_domain(domain_id):
        rclpy.init()
        node = rclpy.create_node(name)
        executor = EventsExecutor()
        executor.add_node(node)
        stopping = threading.Event()

        def spin() -> None:  # spin_once in a loop: EventsExecutor.spin() does not return on shutdown
            while not stopping.is_set():
                executor.spin_once(timeout_sec=0.05)

        spinner = threading.Thread(target=spin, daemon=True)
        try:
            subscribe(node)
            spinner.start()
            yield node
        finally:
            stopping.set()
            if spinner.ident is not None:
                spinner.join(timeout=5)
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown()


def sent_seconds(info: dict) -> float:
    """When a received sample's writer published it (s of the system clock), from the ``MessageInfo`` a
    two-argument subscription callback gets (its DDS source timestamp, ns)."""
    return info["source_timestamp"] * 1e-9


def guidance_input_topic(sequenced: bool) -> str:
    """The topic guidance reads q_a from: the bridge's sequenced copy, or ``/uvms/joint_states``."""
    from uvms_ros import topics

    return SEQUENCED_TOPIC if sequenced else topics.JOINT_STATES


def run_realtime(scenario: str, bridge_params: str, rate: float, stale_timeout: float, duration: float,
                 stop_feedback_after: float | None = None, fake_parameters: dict[str, object] | None = None,
                 bridge_parameters: dict[str, object] | None = None, startup_timeout: float = 60.0,
                 domain_id: int | None = None, sequenced: bool = True,
                 relay: Relay | None = None, restart_bridge_after: float | None = None,
                 operator: RunOperator | None = None, composed: bool = False) -> RunRecord:
    """Run the chain for ``duration`` s of ticks (after the first q_a) and return what the probe recorded.

    ``stop_feedback_after`` (s after the first tick): cut every feedback stream of the fake controller.
    Everything runs in ROS domain ``domain_id`` (default: one reserved for the run); the caller's
    ``ROS_DOMAIN_ID`` is restored afterwards. ``sequenced``: guidance reads q_a from the bridge's
    ``guidance_topic`` (released once the mission answered the tick), see ``bridge_node``.
    ``relay``: one input of one process goes through another process (e.g. a fault injector), see
    :class:`Relay`; its output is ``outputs["relay"]``. ``restart_bridge_after`` (s after the first
    tick; not with ``stop_feedback_after``): kill the bridge with SIGKILL and start it again at once;
    the rest of ``duration`` counts from the new bridge's first tick (its start takes seconds), and
    the killed bridge's output is ``outputs["killed bridge"]``. ``operator``: its entities are made on
    the probe node before the run, and :meth:`RunOperator.act` runs once the first tick arrived.
    ``composed``: mission, guidance and bridge run in one process (``uvms_bringup realtime_container``,
    each with the arguments it takes alone); its output and exit code are those of ``"container"``.
    """
    if restart_bridge_after is not None and stop_feedback_after is not None:
        raise ValueError("restart_bridge_after and stop_feedback_after cannot be combined")
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from uvms_msgs.msg import GuidanceStatus

    from uvms_ros import topics
    from uvms_ros.authority import with_message_info

    def args(params: dict[str, object]) -> list[str]:
        out: list[str] = []
        for key, value in params.items():
            text = str(value).lower() if isinstance(value, bool) else (str(value) if value != "" else "''")
            out += ["-p", f"{key}:={text}"]
        return out

    common = {"scenario": scenario, "use_sim_time": False}
    usual_input = guidance_input_topic(sequenced)
    relays_guidance_input = relay is not None and relay.reader == "guidance" and relay.topic == usual_input
    guidance_input = relay.output if relays_guidance_input else usual_input
    remap = ["-r", f"{topics.JOINT_STATES}:={guidance_input}"] if guidance_input != topics.JOINT_STATES else []
    bridge_extra = {"guidance_topic": SEQUENCED_TOPIC if sequenced else ""}
    commands = {
        "mission": [executable("uvms_mission", "mission_node"), "--ros-args", "--params-file",
                    share("uvms_mission", "config/mission.yaml"), *args(common)],
        "guidance": [executable("uvms_guidance", "guidance_node"), "--ros-args", "--params-file",
                     share("uvms_guidance", "config/guidance.yaml"),
                     *args({**common, "mode": "realtime", "rate": float(rate), "stale_timeout": float(stale_timeout)}),
                     *remap],
        "bridge": [executable("uvms_bridge", "bridge_node"), "--ros-args", "--params-file", bridge_params,
                   *args({**common, "expected_subscribers": 2 if sequenced else 3, **bridge_extra,
                          **(bridge_parameters or {})})],
        "fake_controller": [executable("uvms_bridge", "fake_controller"), "--ros-args",
                            *args({"bridge_params_file": bridge_params, "scenario": scenario,
                                   **(fake_parameters or {})})],
    }
    if relay is not None:
        if relay.reader not in commands:
            raise ValueError(f"relay reader {relay.reader!r} is not one of {sorted(commands)}")
        from uvms_ros.authority import DEFAULT_OWNERS, owner_parameter

        if not relays_guidance_input:  # (guidance's usual input is already remapped to the relay's output)
            commands[relay.reader] += ["-r", f"{relay.topic}:={relay.output}"]
        owned = topics.JOINT_STATES if relays_guidance_input else relay.topic.lstrip("/")
        if owned in DEFAULT_OWNERS:
            commands[relay.reader] += ["-p", f"{owner_parameter(owned)}:={relay.node}"]
        commands["relay"] = relay.command
    if composed:
        if relay is not None or restart_bridge_after is not None:
            raise ValueError("a composed run takes no relay and no bridge restart (its nodes share a process)")
        hosted = [token for name in ("mission", "guidance", "bridge")
                  for token in ("--node", name, *commands.pop(name)[1:])]
        commands = {"container": [executable("uvms_bringup", "realtime_container"), *hosted], **commands}
    record = RunRecord()
    # The probe keeps each sample serialised, with its arrival (monotonic s) and its source timestamp, and
    # decodes after the run (:func:`_decode`): converting five streams to Python as they come took the
    # probe's process some 40 % of a core at 200 Hz, on the cores the measured chain runs on.
    streams = {topics.GUIDANCE_STATUS: GuidanceStatus, topics.DIAGNOSTICS: DiagnosticArray,
               topics.JOINT_STATES: JointState, topics.REFERENCE_JOINT_STATES: JointState}
    if sequenced:
        streams[SEQUENCED_TOPIC] = JointState
    received: dict[str, list[tuple[float, float, bytes]]] = {topic: [] for topic in streams}

    def keeper(samples: list[tuple[float, float, bytes]]) -> Callable[[bytes, dict], None]:
        def keep(data: bytes, info: dict) -> None:
            samples.append((time.monotonic(), sent_seconds(info), data))
        return keep

    def subscribe(probe: Node) -> None:
        for topic, kind in streams.items():
            probe.create_subscription(kind, topic, with_message_info(keeper(received[topic])), topics.live_stream_qos(),
                                      raw=True)
        if operator is not None:
            operator.attach(probe)

    with listening_probe("realtime_probe", subscribe, domain_id) as probe:
        stop_pub = probe.create_publisher(String, "/fake_controller/stop", 10)
        drained: dict[str, tuple[threading.Thread, list[str]]] = {}

        def start(name: str) -> subprocess.Popen[str]:
            """Start ``commands[name]`` with a thread draining its output as it comes: a process whose
            output pipe is full blocks in its next log line (a chatty node once stalled here that way)."""
            process = subprocess.Popen(commands[name], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            lines: list[str] = []
            reader = threading.Thread(target=lambda: lines.extend(process.stdout), daemon=True)
            reader.start()
            drained[name] = (reader, lines)
            return process

        def output_of(name: str) -> str:
            """All ``name`` printed, once its process has ended."""
            reader, lines = drained[name]
            reader.join(timeout=5)
            return "".join(lines)

        processes = {name: start(name) for name in commands}
        try:
            def first_tick_after(start_time: float) -> float | None:
                """Arrival (monotonic s) of the first q_a after ``start_time``; None if none within
                startup_timeout."""
                deadline = time.monotonic() + startup_timeout
                while time.monotonic() < deadline and not any(p.poll() is not None for p in processes.values()):
                    arrivals = [arrival for arrival, _, _ in received[topics.JOINT_STATES] if arrival > start_time]
                    if arrivals:
                        return arrivals[0]  # samples are appended as they arrive
                    time.sleep(0.02)
                return None

            first = first_tick_after(-1.0)
            if first is not None:
                end = first + duration
                if restart_bridge_after is not None:
                    time.sleep(max(0.0, first + restart_bridge_after - time.monotonic()))
                    processes["bridge"].kill()
                    processes["bridge"].wait()
                    record.outputs["killed bridge"] = output_of("bridge")
                    record.restart_time = time.monotonic()
                    processes["bridge"] = start("bridge")
                    resumed = first_tick_after(record.restart_time)
                    end = (time.monotonic() if resumed is None else resumed) + duration - restart_bridge_after
                if operator is not None:
                    operator.act(first)
                if stop_feedback_after is not None:
                    time.sleep(max(0.0, first + stop_feedback_after - time.monotonic()))
                    record.stop_time = time.monotonic()
                    stop_pub.publish(String(data="all"))
                time.sleep(max(0.0, end - time.monotonic()))
        finally:
            for process in processes.values():
                if process.poll() is None:
                    process.send_signal(signal.SIGINT)
            for name, process in processes.items():
                stop_process(process)
                record.outputs[name] = output_of(name)
                record.return_codes[name] = process.returncode
    _decode(received, streams, record)
    return record


def _decode(received: dict[str, list[tuple[float, float, bytes]]], streams: dict[str, Any],
            record: RunRecord) -> None:
    """Fill ``record`` from the probe's serialised samples (arrival, sent, bytes) of each topic."""
    from rclpy.serialization import deserialize_message

    from uvms_ros import topics

    def stamp(msg: Any) -> int:
        return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

    def messages(topic: str) -> Iterator[tuple[float, float, Any]]:
        for arrival, sent, data in received.get(topic, []):
            yield arrival, sent, deserialize_message(data, streams[topic])

    for arrival, sent, msg in messages(topics.GUIDANCE_STATUS):
        record.statuses.append(Status(arrival, stamp(msg), msg.flags, msg.task_error, msg.message,
                                      msg.closure_residual, sent))
    for topic, target in ((topics.JOINT_STATES, record.actual), (topics.REFERENCE_JOINT_STATES, record.references),
                          (SEQUENCED_TOPIC, record.guidance_input)):
        target.extend(ReceivedJointState(arrival, stamp(msg), list(msg.name), list(msg.position),
                                         list(msg.velocity), sent) for arrival, sent, msg in messages(topic))
    for _arrival, _sent, msg in messages(topics.DIAGNOSTICS):
        for status in msg.status:
            level = status.level if isinstance(status.level, int) else int.from_bytes(status.level, "little")
            if level >= 2:  # DiagnosticStatus.ERROR
                record.errors.append(ErrorStatus(status.name.split(":")[0], status.message,
                                                 {kv.key: kv.value for kv in status.values}))
