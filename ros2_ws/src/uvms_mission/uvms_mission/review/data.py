"""Reading a recorded run into a :class:`Run`: the suite topics of a bag as arrays.

:func:`load_run` reads a bag folder, an MCAP file or a run folder (``<run>/bag``)
sequentially, so a bag whose recorder was killed reviews up to its last
complete chunk. Messages are decoded by rclpy when the recorded schema is the
installed definition, else by mcap-ros2-support from the ``ros2msg`` schema
stored in the bag, and read field by field by name: a field or a topic the
bag does not hold is reported as "not recorded", never a crash.

Time bases:

- *sim time* is ``header.stamp`` of each message (the sim's clock); every plot
  and every KPI time uses it. Messages of one tick are matched by equal stamps
  (within ``STAMP_TOLERANCE``). Guidance stamps its reference ``q_r(t_{k+1})``
  with the tick ``t_k`` it answers; the review re-times it to ``t_{k+1}``, the
  instant the sim is to reach it (:func:`~uvms_mission.review.kinematics.reference_series`);
- *log time* is the recorder's reception stamp (sim time under the main job).
  It gives no real-time factor: that comes from the sim's final OK diagnostic
  ``run complete`` on ``/diagnostics`` (key-values ``wall_time``, s, and
  ``real_time_factor``), and is "not available" in a bag without it.
"""

from __future__ import annotations

import importlib
import os
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import deserialize_message

from uvms_core.errors import UvmsError
from uvms_core.messages import STATE_NAMES
from uvms_core.scenario import ScenarioError, load_scenario
from uvms_core.scene_builder import BuiltScene, build_scene
from uvms_mission.bag import (
    BagError,
    UnknownMessageTypeError,
    mcap_file,
    message_definition,
    messages_with_schemas,
)
from uvms_ros.topics import (
    ACTIVE_CHAIN,
    DIAGNOSTICS,
    GUIDANCE_STATUS,
    JOINT_STATES,
    OPERATING_STATE,
    REFERENCE_JOINT_STATES,
    TASK_REFERENCE,
    qualified,
    recorded_namespace,
)

SUITE_TOPICS = (JOINT_STATES, REFERENCE_JOINT_STATES, TASK_REFERENCE, ACTIVE_CHAIN, OPERATING_STATE, GUIDANCE_STATUS)
JOINT_STATE_TOPICS = (JOINT_STATES, REFERENCE_JOINT_STATES, TASK_REFERENCE)
STATUS_FIELDS = ("solve_time", "condition_number", "closure_residual", "task_error", "velocity_residual", "flags")
# ActiveChain field that names the scenario file the mission loaded.
SCENARIO_FIELD = "scenario_file"
RUN_COMPLETE_KEYS = ("wall_time", "real_time_factor")   # key-values of the sim's final OK diagnostic
DIAGNOSTIC_OK = 0
MCAP_MAGIC = b"\x89MCAP0\r\n"
NANOSECONDS = 1e-9
STAMP_TOLERANCE = 1e-6        # s: stamps this close are the same instant (stamps are integer ns)
SCENARIOS = Path("ros2_ws") / "src" / "uvms_core" / "scenarios"   # the suite's scenarios, under UVMS_ROOT


class ReviewError(UvmsError):
    """A bag cannot be reviewed; the message names the path and the reason."""


@dataclass
class JointSeries:
    """A JointState topic as arrays: one row per message, one column per name (NaN when absent)."""

    names: list[str]
    stamps: np.ndarray        # (T,) sim time (s)
    log_times: np.ndarray     # (T,) recorder time (s)
    positions: np.ndarray     # (T, n)
    velocities: np.ndarray    # (T, n)

    def column(self, name: str) -> int:
        """Column of a variable name."""
        return self.names.index(name)


@dataclass
class Switch:
    """One operating-state change of one system."""

    time: float
    system: str
    before: str
    after: str


@dataclass
class Run:
    """Everything a review needs from one bag."""

    bag: Path
    complete: bool                                  # closed file whose summary counts every message read
    topic_counts: dict[str, int]
    series: dict[str, JointSeries]                  # topic → series, recorded JointState topics only
    status: dict[str, np.ndarray]                   # "time" and STATUS_FIELDS present in the bag
    state_times: np.ndarray                         # sim times of the operating-state messages
    state_labels: list[dict[str, str]]              # system → state name, per message
    switches: list[Switch]
    subchain_of: dict[str, str]                     # variable → sub-chain (from the active chain)
    scenario_hint: str | None                       # scenario path the active chain names
    run_complete: dict[str, str] | None             # key-values of the sim's "run complete" diagnostic
    warnings: list[str] = field(default_factory=list)   # what makes the bag suspect (shown in the report)
    built: BuiltScene | None = None                 # the scenario's scene, None without a scenario
    namespace: str = ""                             # the run's ROS namespace ("" at the root), from its topics

    @property
    def joints(self) -> JointSeries | None:
        """The actual joint states."""
        return self.series.get(JOINT_STATES)

    @property
    def step(self) -> float | None:
        """The sim's step Δt (s): the scenario's, else the median stamp interval of the joint states."""
        if self.built is not None:
            return float(self.built.scenario.spec.time.step)
        joints = self.joints
        if joints is None or joints.stamps.size < 2:
            return None
        return float(np.median(np.diff(joints.stamps)))

    def topic(self, name: str) -> str:
        """The recorded name of the suite topic ``name`` (qualified in the run's namespace)."""
        return qualified(name, self.namespace)

    def recorded(self, topic: str) -> bool:
        """Whether the bag holds messages of the suite topic ``topic`` in the run's namespace."""
        return self.topic_counts.get(self.topic(topic), 0) > 0


def resolve_bag(path: str | Path) -> Path:
    """The MCAP file of a run folder (``<run>/bag``), a bag folder or an MCAP file; checks it is MCAP."""
    path = Path(path)
    if not path.exists():
        raise ReviewError(f"{path}: no such file or folder")
    if path.is_dir() and not list(path.glob("*.mcap")) and (path / "bag").is_dir():
        path = path / "bag"
    try:
        file = mcap_file(path)
        with open(file, "rb") as stream:
            magic = stream.read(len(MCAP_MAGIC))
    except BagError as error:
        raise ReviewError(f"{path}: {error}") from None
    except OSError as error:
        raise ReviewError(f"{path}: cannot read: {error.strerror}") from None
    if magic != MCAP_MAGIC:
        raise ReviewError(f"{file}: not an MCAP file (bad magic bytes)")
    return file


def default_output(bag: Path) -> Path:
    """``<run>/review`` for a bag ``<run>/<bag folder>/<file>.mcap``; next to a lone MCAP file otherwise."""
    folder = bag.parent
    run = folder.parent if (folder / "metadata.yaml").is_file() else folder
    return run / "review"


def run_name(bag: Path) -> str:
    """The name of a bag's run folder (``<run>`` of ``<run>/bag/bag_0.mcap``)."""
    return default_output(bag).parent.name


def _stamp(message: Any, fallback: float) -> float:
    """``header.stamp`` in s, or ``fallback`` for a message without a header."""
    header = getattr(message, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return fallback
    return getattr(stamp, "sec", 0) + getattr(stamp, "nanosec", 0) * NANOSECONDS


def _joint_series(rows: list[tuple[float, float, Any]]) -> JointSeries:
    names: dict[str, int] = {}
    for _stamp_s, _log, message in rows:
        for name in getattr(message, "name", []):
            names.setdefault(name, len(names))
    positions = np.full((len(rows), len(names)), np.nan)
    velocities = np.full((len(rows), len(names)), np.nan)
    for k, (_stamp_s, _log, message) in enumerate(rows):
        columns = [names[name] for name in getattr(message, "name", [])]
        for target, values in ((positions, getattr(message, "position", [])),
                               (velocities, getattr(message, "velocity", []))):
            values = np.asarray(values, dtype=float)
            count = min(len(values), len(columns))
            target[k, columns[:count]] = values[:count]
    return JointSeries(list(names), np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                       positions, velocities)


def operating_state_labels(message: Any) -> dict[str, str]:
    """System → state name of one ``uvms_msgs/OperatingState`` message (the code's name when unnamed)."""
    labels = {}
    for system in getattr(message, "systems", []):
        name = getattr(system, "state_name", "") or STATE_NAMES.get(getattr(system, "state", -1), "unknown")
        labels[str(getattr(system, "system", "?"))] = name
    return labels


def state_switches(times: Sequence[float], labels: list[dict[str, str]]) -> list[Switch]:
    """State changes between consecutive operating-state messages (the first message is the initial state)."""
    switches = []
    for k in range(1, len(labels)):
        for system, state in labels[k].items():
            before = labels[k - 1].get(system)
            if before is not None and before != state:
                switches.append(Switch(float(times[k]), system, before, state))
    return switches


def _run_complete(messages: Iterable[Any]) -> dict[str, str] | None:
    """Key-values of the last OK diagnostic status carrying RUN_COMPLETE_KEYS (the sim's end of run)."""
    found = None
    for message in messages:
        for status in getattr(message, "status", []):
            level = getattr(status, "level", None)
            level = level[0] if isinstance(level, (bytes, bytearray)) and level else level
            values = {str(kv.key): str(kv.value) for kv in getattr(status, "values", [])}
            if level == DIAGNOSTIC_OK and all(key in values for key in RUN_COMPLETE_KEYS):
                found = values
    return found


def _order_warnings(series: dict[str, JointSeries]) -> list[str]:
    """A warning per stream whose stamps go backwards (a second publisher on the topic, e.g. DDS cross-talk)."""
    out = []
    for topic, data in series.items():
        backwards = int(np.sum(np.diff(data.stamps) < -STAMP_TOLERANCE))
        if backwards:
            out.append(f"{topic}: stamps go backwards {backwards} times (more than one publisher?); "
                       "KPIs over time are unreliable")
    return out


def load_run(path: str | Path, scenario: str | Path | None = None) -> Run:
    """Read a bag into a :class:`Run`; ``scenario`` overrides the scenario the active chain names.

    Raises :class:`ReviewError` for a missing or unreadable bag or one without any suite topic.
    """
    file = resolve_bag(path)
    suffixes = tuple("/" + topic.lstrip("/") for topic in (*SUITE_TOPICS, DIAGNOSTICS))
    try:
        counts: Counter[str] = Counter()
        recorded: dict[str, list[tuple[float, float, Any]]] = defaultdict(list)
        for record, message in _decode(file, lambda topic: topic.endswith(suffixes), counts):
            log = record.log_time * NANOSECONDS
            recorded[record.topic].append((_stamp(message, log), log, message))
        namespace = recorded_namespace(counts)
    except BagError as error:
        raise ReviewError(f"{file}: {error}") from None
    except ValueError as error:
        raise ReviewError(f"{file}: {error}") from None
    rows = {topic: recorded[qualified(topic, namespace)] for topic in (*SUITE_TOPICS, DIAGNOSTICS)
            if recorded.get(qualified(topic, namespace))}
    if not any(topic in rows for topic in SUITE_TOPICS):
        raise ReviewError(f"{file}: no message on any suite topic ({', '.join(SUITE_TOPICS)}); "
                          f"the bag holds {sorted(counts) or 'no messages'}")
    series = {topic: _joint_series(rows[topic]) for topic in JOINT_STATE_TOPICS if topic in rows}
    status: dict[str, np.ndarray] = {}
    if GUIDANCE_STATUS in rows:
        messages = [m for _s, _l, m in rows[GUIDANCE_STATUS]]
        status["time"] = np.array([s for s, _l, _m in rows[GUIDANCE_STATUS]])
        for name in STATUS_FIELDS:
            if messages and hasattr(messages[0], name):
                status[name] = np.array([float(getattr(m, name)) for m in messages])
    state_rows = rows.get(OPERATING_STATE, [])
    state_times = np.array([s for s, _l, _m in state_rows])
    state_labels = [operating_state_labels(m) for _s, _l, m in state_rows]
    chains = [m for _s, _l, m in rows.get(ACTIVE_CHAIN, [])]
    subchain_of: dict[str, str] = {}
    hint = None
    if chains:
        last = chains[-1]
        subchain_of = dict(zip(getattr(last, "variable_names", []), getattr(last, "subchain_of_variable", [])))
        hint = str(getattr(last, SCENARIO_FIELD, "")) or None
    summary_count, read_count = _summary_count(file), sum(counts.values())
    warnings = _order_warnings(series)
    if summary_count is not None and summary_count != read_count:
        warnings.append(f"the file's summary counts {summary_count} messages, {read_count} could be read "
                        "(a corrupt chunk ends the reading)")
    run = Run(file, summary_count == read_count, dict(counts), series, status, state_times, state_labels,
              state_switches(state_times, state_labels), subchain_of, hint,
              _run_complete(m for _s, _l, m in rows.get(DIAGNOSTICS, [])), warnings, namespace=namespace)
    chosen = scenario if scenario is not None else _find_scenario(hint)
    if chosen is not None:
        run.built = open_scenario(chosen)
        joints = run.joints
        real = run.built.scenario.hardware_variables()
        absent = [v for v in real if joints is not None and v not in joints.names]
        if absent:
            raise ReviewError(f"scenario {chosen} does not match {file}: {run.topic(JOINT_STATES)} lacks its joints "
                              f"{', '.join(absent[:6])}{' ...' if len(absent) > 6 else ''} (pass the right --scenario)")
    elif hint:
        run.warnings.append(f"scenario file {hint} (named by {run.topic(ACTIVE_CHAIN)}) not found: pass --scenario")
    return run


def _summary_count(file: Path) -> int | None:
    """Message count of the MCAP summary, or None without a readable summary (a killed recorder's file)."""
    try:
        with open(file, "rb") as stream:
            summary = make_reader(stream).get_summary()
    except Exception:  # any failure to read the summary means the file was not closed properly
        return None
    return summary.statistics.message_count if summary is not None and summary.statistics is not None else None


def _decode(file: Path, wanted: Callable[[str], bool], counts: Counter[str]) -> Iterable[tuple[Any, Any]]:
    """Decoded messages of the topics ``wanted`` accepts (others are only counted into ``counts``, not decoded).

    A topic whose recorded schema equals the installed definition of its type
    is decoded by rclpy (C, fast); any other (a bag recorded before a message
    gained fields, a type not installed) by mcap-ros2-support from the schema.
    A chunk that fails its CRC ends the reading, as a cut one does (:func:`load_run`
    then finds fewer messages than the file's summary counts).
    """
    factory = DecoderFactory()
    decoders: dict[str, Callable[[bytes], Any]] = {}
    for record, schema in messages_with_schemas(file):
        counts[record.topic] += 1
        if not wanted(record.topic):
            continue
        if record.topic not in decoders:
            decoders[record.topic] = _decoder(factory, schema, file, record.topic)
        try:
            message = decoders[record.topic](record.data)
        except Exception as error:  # any decoder failure means corrupt data: report it, do not crash
            raise ReviewError(f"{file}: cannot decode the {record.topic} message logged at {record.log_time} ns: "
                              f"{error}") from None
        yield record, message


def _message_type(type_name: str) -> type:
    """The installed Python class of ``pkg/msg/Type`` (or ``pkg/Type``)."""
    parts = type_name.split("/")
    return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[-1])


def _decoder(factory: DecoderFactory, schema: Any, file: Path, topic: str) -> Callable[[bytes], Any]:
    """rclpy's deserialiser when the recorded schema is the installed definition, else mcap-ros2-support's."""
    if schema is None:
        raise ReviewError(f"{file}: topic {topic} has no ros2msg schema to decode with")
    try:
        installed = message_definition(schema.name)
    except UnknownMessageTypeError:
        installed = None
    if installed is not None and installed == schema.data.decode(errors="replace"):
        message_type = _message_type(schema.name)
        return lambda data: deserialize_message(data, message_type)
    decoder = factory.decoder_for("cdr", schema)
    if decoder is None:
        raise ReviewError(f"{file}: topic {topic} has no ros2msg schema to decode with")
    return decoder


def _find_scenario(hint: str | None) -> Path | None:
    """The scenario file a recorded path names: as given, under UVMS_ROOT, or in the uvms_core scenarios."""
    if not hint:
        return None
    root = Path(os.environ.get("UVMS_ROOT", "."))
    for candidate in (Path(hint), root / hint, root / SCENARIOS / Path(hint).name):
        if candidate.is_file():
            return candidate
    return None


def open_scenario(path: str | Path) -> BuiltScene:
    """Load and build a scenario's scene, or raise :class:`ReviewError` naming the file."""
    try:
        return build_scene(load_scenario(path))
    except (ScenarioError, OSError) as error:
        raise ReviewError(f"scenario {path}: {error}") from None
