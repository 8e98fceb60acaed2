"""Review of a recorded run: arrays, KPIs, plots, scene pictures, animation and an HTML report.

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
  instant the sim is to reach it (:func:`reference_series`);
- *log time* is the recorder's reception stamp (sim time under the main job).
  It gives no real-time factor: that comes from the sim's final OK diagnostic
  ``run complete`` on ``/diagnostics`` (key-values ``wall_time``, s, and
  ``real_time_factor``), and is "not available" in a bag without it.

The sim publishes only the hardware joints. With the scenario (``--scenario``
or the file the ``/uvms/active_chain`` message names) the recorded joints are
run through the scene's position kinematics (:func:`run_kinematics`):

- the *actual* value of a virtual variable (task ``q_t``, grasp ``q_r``, ...)
  of a closing chain is its closure coordinate (thesis Eq. 7.3): the inverse
  map of the chain applied to the pose of the link it closes on, with the
  hardware joints as recorded and the other virtual chains at the desired
  values of ``/uvms/task_reference``; this is how guidance measures ``q_a``,
  so the task error is ``wrap(q_d − q_a)`` over the primary variables. A
  virtual chain that closes no circuit (the object pose of a scene held by
  grasps) is imposed, not measured: its error shows in the grasp variables;
- end-effector and grasp errors: closure errors of the task and grasp circuits
  with the virtual chains at the desired values;
- closure residual: closure errors of every circuit with the virtual chains
  at guidance's reference ``q_r`` of the same instant;
- vehicle poses (travel, time moving), the scene pictures and the animation.

:func:`review` writes everything into one output folder; :func:`compare`
writes the KPI differences of two runs.
"""

from __future__ import annotations

import base64
import html
import importlib
import json
import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402  (the backend is chosen first)
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from PIL import Image  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402

from uvms_core.kinematics.screws import wrap_angle  # noqa: E402
from uvms_mission.bag import (  # noqa: E402
    BagError,
    UnknownMessageTypeError,
    messages_with_schemas,
    mcap_file,
    message_definition,
)
from uvms_core.errors import UvmsError  # noqa: E402
from uvms_core.messages import FLAG_HOLD, STATE_NAMES  # noqa: E402
from uvms_core.scenario import ScenarioError, load_scenario  # noqa: E402
from uvms_ros.topics import (ACTIVE_CHAIN, DIAGNOSTICS, GUIDANCE_STATUS, JOINT_STATES,  # noqa: E402
                             OPERATING_STATE, REFERENCE_JOINT_STATES, TASK_REFERENCE)
from uvms_core.scene_builder import BuiltScene, build_scene  # noqa: E402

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
SWITCH_WINDOW = 0.05          # s: velocity jumps are looked for this close to a switch
MOVING_SPEED = 0.01           # m/s: a vehicle faster than this is moving
MOVING_RATE = 0.01            # rad/s: ... or turning faster than this
SCENE_SNAPSHOTS = 6
SNAPSHOT_COLOURS = "viridis"  # colour map of the scene picture's instants (early: dark blue, late: yellow)
SCENE_START_GREY, SCENE_END_GREY = "0.7", "0.35"   # the scene under the paths, at the start and at the end
LOG_SCALE_SPAN = 100.0        # a status series spanning more than this ratio (two decades) is plotted on a log scale
FLAT_SPAN = 1e-6              # a y range under this fraction of its centre value is "constant"
FLAT_FLOOR = 1e-9             # ... or under this absolute span (m, rad, s)
PLOT_STYLE = {"axes.formatter.useoffset": False}   # tick labels show values, never "1e-15+2e-3"
ANIMATION_FRAMES = 60
ANIMATION_FPS = 10
ANIMATION_DPI = 80
ANIMATION_WIDTH = 8.0         # inches (640 pixels at ANIMATION_DPI)
FIGURE_DPI = 110
PNG_COMPRESSION = 1           # zlib level: fast to write; the files stay well under a megabyte
LEGEND_LOCATION = "upper right"   # fixed: "best" costs seconds on 4500-sample lines
ROW_LEGEND_WIDTH = 1.9        # inches right of a time-series figure for each row's legend
SMALL_VALUES = 1e-2           # a panel whose |values| stay under this (m, rad) is drawn in milli/micro/nano units
SI_PREFIXES = ((1e-3, "m"), (1e-6, "µ"), (1e-9, "n"))
VEHICLE_TAIL = 1.0            # m: hull drawn this far behind the vehicle reference point
VEHICLE_HALF_WIDTH = 0.6      # m: hull half width beyond the outermost arm mount


class ReviewError(UvmsError):
    """A bag cannot be reviewed; the message names the path and the reason."""


# ---------------------------------------------------------------------------------------------- data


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
    scenario: BuiltScene | None = None

    @property
    def joints(self) -> JointSeries | None:
        """The actual joint states."""
        return self.series.get(JOINT_STATES)

    @property
    def step(self) -> float | None:
        """The sim's step Δt (s): the scenario's, else the median stamp interval of the joint states."""
        if self.scenario is not None:
            return float(self.scenario.scenario.spec.time.step)
        joints = self.joints
        if joints is None or joints.stamps.size < 2:
            return None
        return float(np.median(np.diff(joints.stamps)))

    def recorded(self, topic: str) -> bool:
        """Whether the bag holds messages of ``topic``."""
        return self.topic_counts.get(topic, 0) > 0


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
        for target, values in ((positions, getattr(message, "position", [])), (velocities, getattr(message, "velocity", []))):
            values = np.asarray(values, dtype=float)
            count = min(len(values), len(columns))
            target[k, columns[:count]] = values[:count]
    return JointSeries(list(names), np.array([r[0] for r in rows]), np.array([r[1] for r in rows]), positions, velocities)


def _state_labels(message: Any) -> dict[str, str]:
    labels = {}
    for system in getattr(message, "systems", []):
        name = getattr(system, "state_name", "") or STATE_NAMES.get(getattr(system, "state", -1), "unknown")
        labels[str(getattr(system, "system", "?"))] = name
    return labels


def _switches(times: np.ndarray, labels: list[dict[str, str]]) -> list[Switch]:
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
    try:
        counts: Counter[str] = Counter()
        rows: dict[str, list[tuple[float, float, Any]]] = {topic: [] for topic in (*SUITE_TOPICS, DIAGNOSTICS)}
        for record, message in _decode(file, set(rows), counts):
            log = record.log_time * NANOSECONDS
            rows[record.topic].append((_stamp(message, log), log, message))
    except BagError as error:
        raise ReviewError(f"{file}: {error}") from None
    rows = {topic: found for topic, found in rows.items() if found}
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
    state_labels = [_state_labels(m) for _s, _l, m in state_rows]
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
              _switches(state_times, state_labels), subchain_of, hint,
              _run_complete(m for _s, _l, m in rows.get(DIAGNOSTICS, [])), warnings)
    chosen = scenario if scenario is not None else _find_scenario(hint)
    if chosen is not None:
        run.scenario = open_scenario(chosen)
        joints = run.joints
        real = run.scenario.scenario.hardware_variables()
        absent = [v for v in real if joints is not None and v not in joints.names]
        if absent:
            raise ReviewError(f"scenario {chosen} does not match {file}: {JOINT_STATES} lacks its joints "
                              f"{', '.join(absent[:6])}{' ...' if len(absent) > 6 else ''} (pass the right --scenario)")
    elif hint:
        run.warnings.append(f"scenario file {hint} (named by {ACTIVE_CHAIN}) not found: pass --scenario")
    return run


def _summary_count(file: Path) -> int | None:
    """Message count of the MCAP summary, or None without a readable summary (a killed recorder's file)."""
    try:
        with open(file, "rb") as stream:
            summary = make_reader(stream).get_summary()
    except Exception:  # any failure to read the summary means the file was not closed properly
        return None
    return summary.statistics.message_count if summary is not None and summary.statistics is not None else None


def _decode(file: Path, topics: set[str], counts: Counter[str]) -> Iterable[tuple[Any, Any]]:
    """Decoded messages of ``topics`` (other topics are only counted into ``counts``, not decoded).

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
        if record.topic not in topics:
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
    """The scenario file a recorded path names: as given, under UVMS_ROOT, or in config/scenarios."""
    if not hint:
        return None
    root = Path(os.environ.get("UVMS_ROOT", "."))
    for candidate in (Path(hint), root / hint, root / "config" / "scenarios" / Path(hint).name):
        if candidate.is_file():
            return candidate
    return None


def open_scenario(path: str | Path) -> BuiltScene:
    """Load and build a scenario's scene, or raise :class:`ReviewError` naming the file."""
    try:
        return build_scene(load_scenario(path))
    except (ScenarioError, OSError) as error:
        raise ReviewError(f"scenario {path}: {error}") from None


# ---------------------------------------------------------------------------------------------- kinematics


@dataclass
class Kinematics:
    """Position kinematics of the recorded joints, one row per ``/uvms/joint_states`` message.

    Angles in rad, lengths in m; NaN where an input of that instant is missing.
    """

    times: np.ndarray                    # (T,) sim time (s)
    positions: np.ndarray                # (T, F) scene positions: hardware as recorded, closing virtual chains
                                         #   at their closure coordinates (actual, Eq. 7.3), other virtual
                                         #   chains at q_d (primaries) or q_r
    closure: np.ndarray                  # (T, circuits) max |closure error|, virtual chains at q_r (m or rad)
    ee_position: np.ndarray              # (T, circuits) position error, virtual chains at q_d (m); NaN off
    ee_orientation: np.ndarray           # (T, circuits) orientation error, virtual chains at q_d (rad)
    closing: list[str]                   # closing chain of every circuit
    roles: dict[str, str]                # chain → role
    vehicles: dict[str, np.ndarray]      # vehicle chain → (T, 4, 4) poses
    measured: list[str]                  # scenario variables whose actual value is a closure coordinate
    variables: list[str]                 # scenario variable of every column of ``positions``

    def actual(self, name: str) -> np.ndarray:
        """(T,) actual value of a scenario variable (m or rad)."""
        return self.positions[:, self.variables.index(name)]


def chain_roles(built: BuiltScene) -> dict[str, str]:
    """Role (vehicle, arm, task, grasp, obstacle, error) of every sub-chain."""
    return {name: built.scene.chain(name).role.value for name in built.scene.chain_names}


def virtual_variables(built: BuiltScene) -> set[str]:
    """Scenario variables of the virtual chains (task, grasp, obstacle, ...): not hardware joints."""
    return {v for c in built.scenario.chains if c.virtual for v in c.spec.variables}


def _scene_columns(built: BuiltScene, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """(scene columns, series columns) of the scene variables a series holds."""
    index = {name: k for k, name in enumerate(names)}
    pairs = [(column, index[name]) for column, name in enumerate(built.variables) if name in index]
    return np.array([p[0] for p in pairs], dtype=int), np.array([p[1] for p in pairs], dtype=int)


def _matched_rows(times: np.ndarray, other: np.ndarray) -> np.ndarray:
    """For every time, the row of ``other`` with the same stamp (within STAMP_TOLERANCE), or -1."""
    if other.size == 0:
        return np.full(times.shape, -1)
    order = np.argsort(other, kind="stable")
    sorted_other = other[order]
    position = np.clip(np.searchsorted(sorted_other, times), 1, max(1, sorted_other.size - 1))
    left = np.clip(position - 1, 0, sorted_other.size - 1)
    right = np.clip(position, 0, sorted_other.size - 1)
    nearest = np.where(np.abs(sorted_other[left] - times) <= np.abs(sorted_other[right] - times), left, right)
    matched = order[nearest]
    return np.where(np.abs(other[matched] - times) <= STAMP_TOLERANCE, matched, -1)


def reference_series(run: Run) -> JointSeries | None:
    """``/uvms/reference_joint_states`` re-timed to the instant each reference is for.

    Guidance stamps ``q_r(t_{k+1})`` with ``t_k``; the copy's stamps are ``t_k + Δt``.
    """
    reference, step = run.series.get(REFERENCE_JOINT_STATES), run.step
    if reference is None or step is None:
        return None
    return JointSeries(reference.names, reference.stamps + step, reference.log_times, reference.positions,
                       reference.velocities)


def _set_row(q: np.ndarray, columns: np.ndarray, values: np.ndarray) -> None:
    finite = np.isfinite(values)
    q[columns[finite]] = values[finite]


@dataclass
class _VirtualValues:
    """The virtual-chain values a JointState series gives each ``/uvms/joint_states`` row."""

    scene_columns: np.ndarray
    series_columns: np.ndarray
    series: JointSeries
    rows: np.ndarray                     # row of ``series`` per joint-state row, -1 when it lacks the instant

    @classmethod
    def of(cls, built: BuiltScene, series: JointSeries | None, times: np.ndarray) -> _VirtualValues | None:
        """The virtual variables of ``series`` matched to ``times`` (None without the series)."""
        if series is None:
            return None
        virtual = virtual_variables(built)
        scene_cols, series_cols = _scene_columns(built, [n if n in virtual else "" for n in series.names])
        return cls(scene_cols, series_cols, series, _matched_rows(times, series.stamps))

    def apply(self, q: np.ndarray, row: int) -> bool:
        """Write the values of joint-state ``row`` into scene positions ``q``; False when it has none."""
        if self.rows[row] < 0:
            return False
        _set_row(q, self.scene_columns, self.series.positions[self.rows[row], self.series_columns])
        return True


def run_kinematics(run: Run) -> Kinematics | None:
    """Position kinematics of every recorded tick, or None without scenario or joint states.

    Per row: hardware joints from ``/uvms/joint_states``; virtual chains at the reference ``q_r`` of that
    instant (→ closure residual), then the primary virtual variables at ``q_d`` (→ end-effector and grasp
    errors) and the closing virtual chains at their closure coordinates (→ actual values). A value an
    instant lacks is carried over from the previous row (the scenario's initial configuration at first).
    """
    built, joints = run.scenario, run.joints
    if built is None or joints is None:
        return None
    scene = built.scene
    roles = chain_roles(built)
    closing = list(scene.closing_chains)
    rows = list(scene.system.rows)
    rotation_rows = [k for k, row in enumerate(rows) if row < 3]
    position_rows = [k for k, row in enumerate(rows) if row >= 3]
    virtual = virtual_variables(built)
    hardware_scene, hardware_cols = _scene_columns(built, [n if n not in virtual else "" for n in joints.names])
    planned = _VirtualValues.of(built, reference_series(run), joints.stamps)
    desired = _VirtualValues.of(built, run.series.get(TASK_REFERENCE), joints.stamps)
    measured_chains = [name for name in closing if scene.chain(name).inverse is not None]
    ee_circuits = [k for k, name in enumerate(closing) if roles[name] in ("task", "grasp")]
    vehicle_chains = [name for name, role in roles.items() if role == "vehicle"]
    count = joints.stamps.size
    positions = np.empty((count, scene.dof))
    closure = np.full((count, len(closing)), np.nan)
    ee_position = np.full((count, len(closing)), np.nan)
    ee_orientation = np.full((count, len(closing)), np.nan)
    vehicles = {name: np.empty((count, 4, 4)) for name in vehicle_chains}
    start = scene.positions.copy()
    q = start.copy()
    try:
        for k in range(count):
            _set_row(q, hardware_scene, joints.positions[k, hardware_cols])
            if planned is not None and planned.apply(q, k) and closing:
                scene.set_positions(q)
                closure[k] = np.max(np.abs(scene.closure_errors()), axis=1)
            if desired is not None and desired.apply(q, k) and ee_circuits:
                scene.set_positions(q)
                errors = scene.closure_errors()[ee_circuits]
                ee_position[k, ee_circuits] = np.linalg.norm(errors[:, position_rows], axis=1)
                ee_orientation[k, ee_circuits] = np.max(np.abs(errors[:, rotation_rows]), axis=1)
            scene.set_positions(q)
            for name in vehicle_chains:
                vehicles[name][k] = scene.link_pose(name)
            for name in measured_chains:
                q[scene.chain_slice(name)] = scene.closure_coordinates(name)
            positions[k] = q
    finally:
        scene.set_positions(start)
    measured = [v for name in measured_chains for v in built.variables[scene.chain_slice(name)]]
    return Kinematics(joints.stamps, positions, closure, ee_position, ee_orientation, closing, roles, vehicles,
                      measured, built.variables)


def scene_geometry(built: BuiltScene, q: np.ndarray) -> dict[str, Any]:
    """Points to draw the scene at scene positions ``q``: arms, vehicles, object, grasps (world frame)."""
    scene = built.scene
    scene.set_positions(q)
    roles = chain_roles(built)
    arms, vehicles, grasps = [], [], []
    obj = None
    for chain in built.scenario.chains:
        name, role = chain.name, roles[chain.name]
        if role == "arm":
            dof = scene.chain(name).dof
            points = [scene.base_pose(name)[:3, 3]] + [scene.link_pose(f"{name}:{k}")[:3, 3] for k in range(1, dof + 1)]
            arms.append(np.array(points))
        elif role == "vehicle":
            vehicles.append(_hull(scene.link_pose(name), _mounts(built, name)))
        elif role == "task":
            obj = scene.link_pose(f"{name}:{scene.chain(name).dof}")[:3, 3]
        elif role == "grasp":
            grasps.append(scene.link_pose(f"{name}:{scene.chain(name).dof}")[:3, 3])
    return {"arms": arms, "vehicles": vehicles, "object": obj, "grasps": grasps}


def _mounts(built: BuiltScene, vehicle: str) -> np.ndarray:
    mounts = [(c.spec.mount.x, c.spec.mount.y) for c in built.scenario.chains if c.spec.base == vehicle]
    return np.array(mounts or [(1.0, 0.0)])


def _hull(pose: np.ndarray, mounts: np.ndarray) -> np.ndarray:
    """Closed outline of a vehicle (body-frame box from behind its reference point to its arm mounts)."""
    front = max(float(np.max(mounts[:, 0])), 0.5)
    half = float(np.max(np.abs(mounts[:, 1]))) + VEHICLE_HALF_WIDTH
    corners = np.array([[-VEHICLE_TAIL, -half, 0, 1], [front, -half, 0, 1], [front, half, 0, 1],
                        [-VEHICLE_TAIL, half, 0, 1], [-VEHICLE_TAIL, -half, 0, 1]])
    return (pose @ corners.T).T[:, :3]


# ---------------------------------------------------------------------------------------------- KPIs


@dataclass
class Kpi:
    """One key performance indicator; ``value`` is None when the bag lacks what it needs (``note`` says why)."""

    name: str
    value: float | int | None
    unit: str
    description: str
    note: str = ""
    detail: Any = None

    def to_json(self) -> dict[str, Any]:
        """The KPI as a JSON object."""
        out = {"value": self.value, "unit": self.unit, "description": self.description}
        if self.note:
            out["note"] = self.note
        if self.detail is not None:
            out["detail"] = self.detail
        return out


def _finite(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return values[np.isfinite(values)]


def _max(values: np.ndarray) -> float | None:
    finite = _finite(values)
    return float(np.max(finite)) if finite.size else None


def _row_max(values: np.ndarray) -> np.ndarray:
    """Max of each row over its finite entries (NaN for a row without any)."""
    finite = np.isfinite(values)
    rows = np.max(np.where(finite, values, -np.inf), axis=1, initial=-np.inf)
    return np.where(finite.any(axis=1), rows, np.nan)


def _rms(values: np.ndarray) -> float | None:
    finite = _finite(values)
    return float(np.sqrt(np.mean(finite**2))) if finite.size else None


@dataclass
class TaskErrors:
    """Desired (``/uvms/task_reference``) and actual primary variables at the task-reference stamps."""

    times: np.ndarray                 # (T,) sim time (s) of each task-reference message
    names: list[str]                  # every variable the task reference names
    desired: np.ndarray               # (T, n) q_d (m or rad); NaN where a message lacks the variable
    actual: np.ndarray                # (T, n) q_a (m or rad); NaN where not measured or not recorded
    errors: np.ndarray                # (T, n) q_d − q_a, angles wrapped to (−π, π] when the scene is known
    unmeasured: dict[str, str]        # variable → why it has no actual value


def task_errors(run: Run, kinematics: Kinematics | None) -> TaskErrors | None:
    """Desired vs actual task variables, or None when the task reference or the joint states are not recorded.

    Actual values: hardware joints as recorded; virtual variables of closing chains by their closure
    coordinates (:func:`run_kinematics`, needs the scenario); without the scenario only what
    ``/uvms/joint_states`` holds.
    """
    desired, joints = run.series.get(TASK_REFERENCE), run.joints
    if desired is None or joints is None:
        return None
    rows = _matched_rows(desired.stamps, joints.stamps)
    valid = rows >= 0
    built = run.scenario
    virtual = virtual_variables(built) if built is not None else set()
    actual = np.full(desired.positions.shape, np.nan)
    unmeasured: dict[str, str] = {}
    revolute = np.zeros(len(desired.names), dtype=bool)
    for column, name in enumerate(desired.names):
        if name in virtual and kinematics is not None and name in kinematics.measured:
            source = kinematics.actual(name)
        elif name not in virtual and name in joints.names:
            source = joints.positions[:, joints.column(name)]
        else:
            unmeasured[name] = ("imposed, not measured: its chain closes no circuit (its error shows in the "
                                "grasp variables)" if name in virtual else
                                f"not in {JOINT_STATES}; a virtual variable's actual value needs the scenario")
            continue
        actual[valid, column] = source[rows[valid]]
        if built is not None:
            revolute[column] = bool(built.scene.revolute_mask[built.scene.indices([built.scene_name[name]])][0])
    errors = desired.positions - actual
    errors[:, revolute] = wrap_angle(errors[:, revolute])
    return TaskErrors(desired.stamps, list(desired.names), desired.positions, actual, errors, unmeasured)


def _error_norm(errors: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row over its finite entries (NaN for a row without any)."""
    finite = np.isfinite(errors)
    norm = np.sqrt(np.sum(np.where(finite, errors, 0.0) ** 2, axis=1))
    return np.where(finite.any(axis=1), norm, np.nan)


def _missing(what: str) -> str:
    return f"not recorded: {what}"


def compute_kpis(run: Run, kinematics: Kinematics | None) -> list[Kpi]:
    """Every KPI of a run (see the module docstring and each KPI's description)."""
    kpis: list[Kpi] = []
    kpis += _task_kpis(run, kinematics)
    kpis += _kinematic_kpis(kinematics)
    kpis += _switch_kpis(run)
    kpis += _status_kpis(run)
    kpis.append(_real_time_factor(run))
    return kpis


def _task_kpis(run: Run, kinematics: Kinematics | None) -> list[Kpi]:
    result = task_errors(run, kinematics)
    description = (f"norm over the primary variables of q_d ({TASK_REFERENCE}) − q_a (hardware joints as "
                   f"recorded, virtual variables by closure of the scene), angles wrapped")
    if result is None:
        note = _missing(f"{TASK_REFERENCE} or {JOINT_STATES}")
        return [Kpi("task_error_max", None, "m or rad", description, note),
                Kpi("task_error_rms", None, "m or rad", description, note)]
    norm = _error_norm(result.errors)
    per_variable = {name: _max(np.abs(result.errors[:, k])) for k, name in enumerate(result.names)}
    note = "; ".join(f"{name}: {why}" for name, why in _grouped(result.unmeasured).items())
    return [Kpi("task_error_max", _max(norm), "m or rad", "max over time of the " + description, note,
                detail=per_variable),
            Kpi("task_error_rms", _rms(norm), "m or rad", "RMS over time of the " + description, note)]


def _grouped(reasons: dict[str, str]) -> dict[str, str]:
    """``{"q_t1, q_t2": reason}`` from ``{"q_t1": reason, "q_t2": reason}``."""
    names: dict[str, list[str]] = {}
    for name, reason in reasons.items():
        names.setdefault(reason, []).append(name)
    return {", ".join(members): reason for reason, members in names.items()}


def _kinematic_kpis(kinematics: Kinematics | None) -> list[Kpi]:
    names = [("ee_position_error_max", "m"), ("ee_position_error_rms", "m"), ("ee_orientation_error_max", "rad"),
             ("grasp_position_error_max", "m"), ("grasp_orientation_error_max", "rad"),
             ("closure_residual_fk_max", "m or rad"), ("vehicle_travel", "m"), ("vehicle_time_moving", "s")]
    descriptions = {
        "ee_position_error_max": "max over time and task/grasp circuits of the position closure error with the "
                                 "recorded joints and the desired virtual chains (q_d)",
        "ee_position_error_rms": "RMS over time of the largest task/grasp position closure error",
        "ee_orientation_error_max": "max orientation closure error of the task/grasp circuits (desired virtual chains)",
        "grasp_position_error_max": "max position closure error of the grasp circuits (desired virtual chains)",
        "grasp_orientation_error_max": "max orientation closure error of the grasp circuits (desired virtual chains)",
        "closure_residual_fk_max": f"max |closure error| of every circuit with the recorded joints and the virtual "
                                   f"chains at guidance's reference q_r of the same instant ({REFERENCE_JOINT_STATES})",
        "vehicle_travel": "path length of the vehicle reference points (sum over vehicles)",
        "vehicle_time_moving": f"sim time during which any vehicle moves faster than {MOVING_SPEED} m/s "
                               f"or turns faster than {MOVING_RATE} rad/s",
    }
    if kinematics is None:
        note = f"needs the scenario (--scenario) and {JOINT_STATES}"
        return [Kpi(name, None, unit, descriptions[name], note) for name, unit in names]
    ee = [k for k, c in enumerate(kinematics.closing) if kinematics.roles[c] in ("task", "grasp")]
    grasp = [k for k, c in enumerate(kinematics.closing) if kinematics.roles[c] == "grasp"]
    per_tick = _row_max(kinematics.ee_position[:, ee])
    values: dict[str, Any] = {
        "ee_position_error_max": _max(per_tick),
        "ee_position_error_rms": _rms(per_tick),
        "ee_orientation_error_max": _max(kinematics.ee_orientation[:, ee]) if ee else None,
        "grasp_position_error_max": _max(kinematics.ee_position[:, grasp]) if grasp else None,
        "grasp_orientation_error_max": _max(kinematics.ee_orientation[:, grasp]) if grasp else None,
        "closure_residual_fk_max": _max(kinematics.closure),
    }
    notes = {
        "ee_position_error_max": "" if ee else "the scene has no task or grasp circuit",
        "grasp_position_error_max": "" if grasp else "the scene has no grasp chain",
        "closure_residual_fk_max": "" if kinematics.closing else "the scene has no circuit",
    }
    notes["ee_position_error_rms"] = notes["ee_orientation_error_max"] = notes["ee_position_error_max"]
    notes["grasp_orientation_error_max"] = notes["grasp_position_error_max"]
    if values["ee_position_error_max"] is None and ee:
        notes["ee_position_error_max"] = notes["ee_position_error_rms"] = _missing(TASK_REFERENCE)
    if values["closure_residual_fk_max"] is None and kinematics.closing:
        notes["closure_residual_fk_max"] = _missing(REFERENCE_JOINT_STATES)
    travel, moving, per_vehicle = vehicle_motion(kinematics)
    values["vehicle_travel"], values["vehicle_time_moving"] = travel, moving
    kpis = [Kpi(name, values[name], unit, descriptions[name], notes.get(name, "")) for name, unit in names]
    kpis[-2].detail = {name: v[0] for name, v in per_vehicle.items()}
    kpis[-1].detail = {name: v[1] for name, v in per_vehicle.items()}
    return kpis


def _rotation_angle(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Angle (rad) of the relative rotation between two stacks of poses."""
    relative = np.einsum("kji,kjl->kil", first[:, :3, :3], second[:, :3, :3])
    return np.arccos(np.clip((np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))


def vehicle_motion(kinematics: Kinematics) -> tuple[float | None, float | None, dict[str, tuple[float, float]]]:
    """(total travel m, time any vehicle moves s, vehicle → (travel, time moving))."""
    if not kinematics.vehicles or kinematics.times.size < 2:
        return None, None, {}
    dt = np.diff(kinematics.times)
    any_moving = np.zeros(dt.size, dtype=bool)
    per_vehicle = {}
    for name, poses in kinematics.vehicles.items():
        step = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
        turn = _rotation_angle(poses[:-1], poses[1:])
        moving = (step > MOVING_SPEED * dt) | (turn > MOVING_RATE * dt)
        any_moving |= moving
        per_vehicle[name] = (float(np.sum(step)), float(np.sum(dt[moving])))
    return sum(v[0] for v in per_vehicle.values()), float(np.sum(dt[any_moving])), per_vehicle


def velocity_jump(joints: JointSeries, time: float) -> float | None:
    """Max |Δ velocity| between consecutive joint-state samples ending within SWITCH_WINDOW of ``time``
    (boundary included: a sample SWITCH_WINDOW away counts whatever the rounding of its stamp)."""
    later = np.nonzero(np.abs(joints.stamps[1:] - time) <= SWITCH_WINDOW + STAMP_TOLERANCE)[0] + 1
    if later.size == 0:
        return None
    jumps = np.abs(joints.velocities[later] - joints.velocities[later - 1])
    return _max(jumps)


def _switch_kpis(run: Run) -> list[Kpi]:
    jump_description = (f"max |Δ joint velocity| between consecutive {JOINT_STATES} samples within "
                        f"±{SWITCH_WINDOW} s of a switch")
    if not run.recorded(OPERATING_STATE):
        note = _missing(OPERATING_STATE)
        return [Kpi("state_switches", None, "", "operating-state changes", note),
                Kpi("velocity_jump_at_switch_max", None, "m/s or rad/s", jump_description, note)]
    switches = [{"time": s.time, "system": s.system, "from": s.before, "to": s.after} for s in run.switches]
    jumps = [velocity_jump(run.joints, s.time) if run.joints is not None else None for s in run.switches]
    for entry, jump in zip(switches, jumps):
        entry["velocity_jump"] = jump
    known = [j for j in jumps if j is not None]
    note = "" if run.switches else "no switch"
    if run.switches and run.joints is None:
        note = _missing(JOINT_STATES)
    return [Kpi("state_switches", len(run.switches), "", "operating-state changes (times in detail)", detail=switches),
            Kpi("velocity_jump_at_switch_max", max(known) if known else None, "m/s or rad/s", jump_description, note)]


def _status_kpis(run: Run) -> list[Kpi]:
    status = run.status
    flags = status.get("flags")
    held = (flags.astype(np.int64) & FLAG_HOLD) != 0 if flags is not None else None
    solved = ~held if held is not None else slice(None)
    specs = [("solve_time_median", "ms", "solve_time", lambda v: float(np.median(v)) * 1e3,
              "median guidance solve time over the ticks that solved (not held)"),
             ("solve_time_p99", "ms", "solve_time", lambda v: float(np.percentile(v, 99)) * 1e3,
              "99th percentile (linear interpolation) of the guidance solve time over the ticks that solved"),
             ("condition_number_max", "", "condition_number", lambda v: float(np.max(v)),
              "max condition number of N_s (2-norm)"),
             ("closure_residual_max", "m or rad", "closure_residual", lambda v: float(np.max(v)),
              "max closure residual reported by guidance (its reference q_r, position kinematics)")]
    kpis = []
    for name, unit, source, reduce, description in specs:
        values = status.get(source, np.array([]))
        values = _finite(values[solved] if name.startswith("solve_time") and values.size else values)
        note = "" if values.size else _missing(f"{GUIDANCE_STATUS}.{source}")
        if not values.size and source in status:
            note = "guidance held every tick"
        kpis.append(Kpi(name, reduce(values) if values.size else None, unit, description, note))
    kpis.append(Kpi("guidance_held_ticks", int(np.sum(held)) if held is not None else None, "",
                    "ticks on which guidance held the last safe reference (FLAG_HOLD)",
                    "" if held is not None else _missing(f"{GUIDANCE_STATUS}.flags")))
    return kpis


def _real_time_factor(run: Run) -> Kpi:
    description = ("simulated time / wall time of the sim's stepping, from its final OK 'run complete' "
                   f"diagnostic on {DIAGNOSTICS}")
    values = run.run_complete
    if values is None:
        reason = "not available: no 'run complete' diagnostic in the bag"
        if not run.complete:
            reason += " (the recording was cut short)"
        return Kpi("real_time_factor", None, "", description, reason)
    try:
        detail = {"wall_time_s": float(values["wall_time"])}
        if "sim_time" in values:
            detail["sim_time_s"] = float(values["sim_time"])
        factor = float(values["real_time_factor"])
    except ValueError as error:
        return Kpi("real_time_factor", None, "", description, f"not available: unreadable run-complete diagnostic: {error}")
    return Kpi("real_time_factor", factor, "", description, detail=detail)


def format_value(value: Any) -> str:
    """A KPI value for a table."""
    if value is None:
        return "–"
    if isinstance(value, int):
        return str(value)
    return f"{value:.4g}"


def kpi_table(kpis: Sequence[Kpi]) -> str:
    """The KPIs as a Markdown table."""
    lines = ["| KPI | value | unit | note |", "|---|---|---|---|"]
    for kpi in kpis:
        note = kpi.note
        if kpi.name == "state_switches" and kpi.detail:
            note = ", ".join(f"{s['system']} {s['from']}→{s['to']} at {s['time']:.2f} s" for s in kpi.detail)
        lines.append(f"| {kpi.name} | {format_value(kpi.value)} | {kpi.unit} | {note} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- plots


def variable_groups(run: Run, names: Sequence[str]) -> list[tuple[str, list[str], str]]:
    """(title, variables, unit) groups for plotting: by sub-chain (titled with its role) and unit when known."""
    built = run.scenario
    unit_of: dict[str, str] = {}
    chain_of: dict[str, str] = dict(run.subchain_of)
    title_of: dict[str, str] = {}
    if built is not None:
        revolute = dict(zip(built.scene.variables, built.scene.revolute_mask.tolist()))
        roles = chain_roles(built)
        for name in names:
            if name in built.scene_name:
                unit_of[name] = "rad" if revolute[built.scene_name[name]] else "m"
                chain_of[name] = built.scene_name[name].split(".")[0]
                title_of[chain_of[name]] = f"{roles[chain_of[name]]} {chain_of[name]}"
    groups: dict[tuple[str, str], list[str]] = {}
    for name in names:
        key = (chain_of.get(name, name), unit_of.get(name, "m or rad"))
        groups.setdefault(key, []).append(name)
    return [(title_of.get(chain, chain), members, unit) for (chain, unit), members in groups.items()]


def _shade_states(axes: Axes, run: Run, end: float) -> None:
    """Shade operating-state episodes and mark switches with vertical lines."""
    if not run.state_labels:
        return
    labels = [", ".join(f"{s}:{st}" for s, st in sorted(label.items())) for label in run.state_labels]
    palette = {}
    for k, label in enumerate(labels):
        palette.setdefault(label, plt.cm.Pastel1(len(palette) % 9))
        stop = run.state_times[k + 1] if k + 1 < len(labels) else end
        axes.axvspan(run.state_times[k], stop, color=palette[label], alpha=0.35, lw=0)
    for switch in run.switches:
        axes.axvline(switch.time, color="k", ls=":", lw=1)


def _state_legend(figure: Figure, run: Run) -> None:
    if not run.state_labels:
        return
    labels = list(dict.fromkeys(", ".join(f"{s}:{st}" for s, st in sorted(l.items())) for l in run.state_labels))
    handles = [plt.Rectangle((0, 0), 1, 1, color=plt.cm.Pastel1(k % 9), alpha=0.6) for k in range(len(labels))]
    handles.append(plt.Line2D([], [], color="k", ls=":"))
    figure.legend(handles, labels + ["state switch"], loc="upper center", ncol=min(4, len(labels) + 1),
                  fontsize=8, frameon=False)


def _margins(figure: Figure, top: float = 0.7, bottom: float = 0.55, left: float = 1.0, right: float = 0.25) -> None:
    """Fixed margins in inches (top room for the state legend); cheaper than tight_layout."""
    width, height = figure.get_size_inches()
    figure.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height, top=1 - top / height,
                           hspace=0.3, wspace=0.3)


def si_scale(values: np.ndarray, unit: str) -> tuple[float, str]:
    """(factor, unit) that make small values readable: ``values / factor`` in mm, µm, nm (mrad, ...).

    Applies to units "m", "rad", "m or rad" and their rates ("m/s", ...) when the largest |value| lies
    between 1 nm (nrad) and SMALL_VALUES; otherwise (1, ``unit``): smaller values are round-off and read
    best as such (the axis shows its ×1e-16 multiplier).
    """
    parts = unit.split(" or ")
    if any(part.split("/")[0] not in ("m", "rad") for part in parts):
        return 1.0, unit
    largest = _max(np.abs(values))
    if largest is None or not SI_PREFIXES[-1][0] <= largest < SMALL_VALUES:
        return 1.0, unit
    factor, prefix = next((f, p) for f, p in SI_PREFIXES if largest >= f)
    return factor, " or ".join(prefix + part for part in parts)


def _row_legend(ax: Axes, handles: list[Any], labels: list[str]) -> None:
    """The legend of one row of a time-series figure, right of its last panel (never over the data)."""
    ax.legend(handles, labels, fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False,
              ncol=2 if len(labels) > 8 else 1)


def _readable_limits(ax: Axes) -> None:
    """Widen a linear y axis whose data is constant to rounding (else ticks read 0.0019999999999998)."""
    if ax.name != "rectilinear" or ax.get_yscale() != "linear":
        return
    low, high = ax.get_ylim()
    centre = 0.5 * (low + high)
    if high - low < FLAT_SPAN * max(abs(centre), FLAT_FLOOR):
        half = max(0.05 * abs(centre), FLAT_FLOOR)
        ax.set_ylim(centre - half, centre + half)


def _save(figure: Figure, path: Path) -> Path:
    for ax in figure.axes:
        _readable_limits(ax)
    figure.savefig(path, dpi=FIGURE_DPI, pil_kwargs={"compress_level": PNG_COMPRESSION})
    plt.close(figure)
    return path


def plot_task(run: Run, task: TaskErrors | None, path: Path) -> Path | None:
    """Desired vs actual task variables (left) and their errors (right) over sim time, one row per
    sub-chain and unit (small values in mm, µm, ... so that tick labels stay plain numbers)."""
    if task is None or not task.names:
        return None
    groups = variable_groups(run, task.names)
    figure, axes = plt.subplots(len(groups), 2, figsize=(12 + ROW_LEGEND_WIDTH, 2.4 * len(groups) + 0.8),
                                squeeze=False, sharex=True)
    for row, (title, members, unit) in enumerate(groups):
        columns = [task.names.index(name) for name in members]
        left, right = axes[row]
        scale, scaled_unit = si_scale(np.concatenate([task.desired[:, columns], task.actual[:, columns]]), unit)
        error_scale, error_unit = si_scale(task.errors[:, columns], unit)
        handles, labels = [], []
        for name, column in zip(members, columns):
            line, = left.plot(task.times, task.desired[:, column] / scale, "--", lw=1.2)
            handles.append(line)
            if name in task.unmeasured:
                labels.append(f"{name} (q_a not measured)")
                continue
            labels.append(name)
            left.plot(task.times, task.actual[:, column] / scale, color=line.get_color(), lw=0.9)
            right.plot(task.times, task.errors[:, column] / error_scale, color=line.get_color(), lw=0.9)
        handles += [plt.Line2D([], [], color="0.3", ls="--"), plt.Line2D([], [], color="0.3")]
        labels += ["desired q_d", "actual q_a"]
        left.set_ylabel(f"{title} [{scaled_unit}]")
        right.set_ylabel(f"{title} error [{error_unit}]")
        if not right.lines:
            right.text(0.5, 0.5, "not measured (imposed)", ha="center", va="center", transform=right.transAxes,
                       color="0.4")
        _row_legend(right, handles, labels)
        for ax in (left, right):
            _shade_states(ax, run, float(task.times[-1]))
            ax.grid(alpha=0.3)
    axes[0, 0].set_title("task variables: desired q_d (dashed) and actual q_a (solid)")
    axes[0, 1].set_title("task error q_d − q_a")
    return _finish_time_figure(figure, axes, run, path)


def _finish_time_figure(figure: Any, axes: Any, run: Run, path: Path) -> Path:
    """Label the bottom row's time axes, add the state legend and margins, and save."""
    for ax in axes[-1]:
        ax.set_xlabel("sim time [s]")
    _state_legend(figure, run)
    _margins(figure, right=ROW_LEGEND_WIDTH)
    return _save(figure, path)


def plot_joints(run: Run, path: Path) -> Path | None:
    """Every hardware joint's position and velocity, reference q_r (dashed, at the instant it is for) and
    actual, with the operating-state episodes shaded and the switches dotted."""
    joints = run.joints
    if joints is None:
        return None
    reference = reference_series(run)
    built = run.scenario
    names = joints.names
    if built is not None:
        virtual = virtual_variables(built)
        names = [n for n in names if n not in virtual]
    if not names:
        return None
    groups = variable_groups(run, names)
    figure, axes = plt.subplots(len(groups), 2, figsize=(12 + ROW_LEGEND_WIDTH, 2.3 * len(groups) + 0.8),
                                squeeze=False, sharex=True)
    end = float(joints.stamps[-1])
    for row, (title, members, unit) in enumerate(groups):
        columns = [joints.column(name) for name in members]
        for column, (attribute, axis_unit) in enumerate((("positions", unit), ("velocities", f"{unit}/s"))):
            ax = axes[row, column]
            scale, scaled_unit = si_scale(getattr(joints, attribute)[:, columns], axis_unit)
            for name, index in zip(members, columns):
                line, = ax.plot(joints.stamps, getattr(joints, attribute)[:, index] / scale, lw=0.9, label=name)
                if reference is not None and name in reference.names:
                    ax.plot(reference.stamps, getattr(reference, attribute)[:, reference.column(name)] / scale, "--",
                            color=line.get_color(), lw=1.2, alpha=0.8)
            ax.set_ylabel(f"{title} [{scaled_unit}]")
            ax.grid(alpha=0.3)
            _shade_states(ax, run, end)
        handles, labels = axes[row, 0].get_legend_handles_labels()
        if reference is not None:
            handles += [plt.Line2D([], [], color="0.3", ls="--"), plt.Line2D([], [], color="0.3")]
            labels += ["reference q_r", "actual"]
        _row_legend(axes[row, 1], handles, labels)
    reference_note = " (solid: actual, dashed: reference)" if reference is not None else " (reference not recorded)"
    axes[0, 0].set_title("joint positions" + reference_note)
    axes[0, 1].set_title("joint velocities" + reference_note)
    return _finish_time_figure(figure, axes, run, path)


def plot_guidance(run: Run, path: Path) -> Path | None:
    """Guidance solve time, condition number, closure residual and task error over sim time (held ticks marked)."""
    status = run.status
    panels = [(name, label, unit) for name, label, unit in (
        ("solve_time", "solve time\n(wall clock)", "ms"), ("condition_number", "condition number of N_s", ""),
        ("closure_residual", "closure residual", "m or rad"), ("task_error", "task error", "m or rad"))
        if name in status]
    if not panels:
        return None
    held = (status["flags"].astype(np.int64) & FLAG_HOLD) != 0 if "flags" in status else np.zeros(0, dtype=bool)
    figure, axes = plt.subplots(len(panels), 1, figsize=(10, 2.2 * len(panels) + 0.6), sharex=True, squeeze=False)
    for ax, (name, label, unit) in zip(axes[:, 0], panels):
        values = status[name] * (1e3 if name == "solve_time" else 1.0)
        positive = values[values > 0]
        if name != "solve_time" and positive.size and positive.max() > LOG_SCALE_SPAN * positive.min():
            ax.set_yscale("log")
            ax.yaxis.set_minor_formatter(NullFormatter())   # labelled decades only (minor labels collide)
        else:
            scale, unit = si_scale(values, unit)
            values = values / scale
        ax.plot(status["time"], values, lw=0.8)
        ax.set_ylabel(f"{label} [{unit}]" if unit else label)
        ax.grid(alpha=0.3)
        _shade_states(ax, run, float(status["time"][-1]))
    if held.any():
        axes[0, 0].plot(status["time"][held], np.zeros(int(held.sum())), "|", color="tab:red", ms=8,
                        label=f"held tick ({int(held.sum())})")
        axes[0, 0].legend(fontsize=7, loc=LEGEND_LOCATION)
    axes[0, 0].set_title("guidance status per tick")
    axes[-1, 0].set_xlabel("sim time [s]")
    _state_legend(figure, run)
    _margins(figure)
    return _save(figure, path)


def _task_chain(built: BuiltScene) -> str | None:
    """The scene's task chain (the imposed pose of the end effector or object), if any."""
    return next((c.name for c in built.scenario.chains if built.scene.chain(c.name).role.value == "task"), None)


def desired_task_path(run: Run, kinematics: Kinematics, rows: Sequence[int]) -> np.ndarray | None:
    """(len(rows), 3) position of the task frame (end of the task chain) with the task chain at q_d (m).

    NaN where the task reference lacks the instant; None without a task chain or task reference.
    """
    built, desired = run.scenario, run.series.get(TASK_REFERENCE)
    name = _task_chain(built) if built is not None else None
    if name is None or desired is None:
        return None
    scene_cols, series_cols = _scene_columns(built, desired.names)
    matched = _matched_rows(kinematics.times[list(rows)], desired.stamps)
    out = np.full((len(rows), 3), np.nan)
    start = built.scene.positions.copy()
    try:
        for k, (row, source) in enumerate(zip(rows, matched)):
            if source < 0:
                continue
            q = kinematics.positions[row].copy()
            _set_row(q, scene_cols, desired.positions[source, series_cols])
            built.scene.set_positions(q)
            out[k] = built.scene.end_pose(name)[:3, 3]
    finally:
        built.scene.set_positions(start)
    return out


def plot_trajectories(run: Run, kinematics: Kinematics | None, path: Path) -> Path | None:
    """Vehicle, end-effector and desired task-frame paths (plane, or a 3D view for spatial scenes)."""
    if kinematics is None or run.scenario is None:
        return None
    built = run.scenario
    spatial = built.scenario.spec.screw_system == "spatial"
    rows = _subsample(kinematics.times.size, 400)
    geometry = [scene_geometry(built, q) for q in kinematics.positions[rows]]
    figure = plt.figure(figsize=(8 + ROW_LEGEND_WIDTH, 7))
    ax = figure.add_subplot(projection="3d" if spatial else None)
    dims = 3 if spatial else 2
    _draw_scene(ax, geometry[0], dims, 0.5, SCENE_START_GREY, label="scene at start")
    _draw_scene(ax, geometry[-1], dims, 0.8, SCENE_END_GREY, label="scene at end")
    colours = iter(plt.get_cmap("tab10")(np.arange(10)))
    for name, poses in kinematics.vehicles.items():
        colour = next(colours, None)
        ax.plot(*poses[rows, :3, 3].T[:dims], lw=2.5, color=colour, label=f"vehicle {name} reference point")
        ax.plot(*poses[rows[-1], :3, 3, None][:dims], "o", color=colour, ms=6)
    arms = [c.name for c in built.scenario.chains if built.scene.chain(c.name).role.value == "arm"]
    for k, arm in enumerate(arms):
        ends = np.array([g["arms"][k][-1] for g in geometry])
        ax.plot(*ends.T[:dims], lw=1.4, color=next(colours, None), label=f"end effector of {arm}")
    wanted = desired_task_path(run, kinematics, rows)
    if wanted is not None:
        task = _task_chain(built)
        label = "task frame, desired q_d" if task in kinematics.closing else "object, desired q_d (imposed)"
        ax.plot(*wanted.T[:dims], ":", color="k", lw=1.5, label=label)
    _draw_obstacles(ax, built, dims)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if spatial:
        ax.set_zlabel("z [m]")
    else:
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    ax.set_title(f"paths over {kinematics.times[0]:.1f}–{kinematics.times[-1]:.1f} s (dot: vehicle at the end)",
                 fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    _margins(figure, top=0.4, right=ROW_LEGEND_WIDTH + 0.3)
    return _save(figure, path)


def _subsample(count: int, wanted: int) -> list[int]:
    """At most ``wanted`` evenly spread row indices of ``count`` rows, first and last included."""
    if count <= wanted:
        return list(range(count))
    return sorted(set(np.linspace(0, count - 1, wanted).round().astype(int).tolist()))


def _draw_scene(ax: Axes, geometry: dict[str, Any], dims: int, alpha: float, colour: Any = None,
                label: str | None = None) -> list[Any]:
    """Draw one configuration; returns the artists (for animation).

    Vehicles are outlines, arms lines with joint dots, the object (task frame) a square with its grasps;
    by default each kind in its own colour, with ``colour`` everything in that colour (one instant of several).
    """
    artists = []
    vehicle, arm_colour, grasp_colour = ("tab:blue", "tab:orange", "tab:green") if colour is None else (colour,) * 3
    for hull in geometry["vehicles"]:
        artists += ax.plot(*hull.T[:dims], color=vehicle, lw=1.5, alpha=alpha)
    for arm in geometry["arms"]:
        artists += ax.plot(*arm.T[:dims], "-o", color=arm_colour, lw=2, ms=3, alpha=alpha)
    if geometry["object"] is not None:
        artists += ax.plot(*geometry["object"][:dims, None], "s", color=grasp_colour, ms=6, alpha=alpha)
        for grasp in geometry["grasps"]:
            segment = np.array([geometry["object"], grasp])
            artists += ax.plot(*segment.T[:dims], color=grasp_colour, lw=1.5, alpha=alpha)
    if label and artists:
        artists[0].set_label(label)
    return artists


def _draw_obstacles(ax: Axes, built: BuiltScene, dims: int) -> None:
    for obstacle in built.scenario.spec.obstacles:
        centre = np.array(list(obstacle.position) + [0.0] * (3 - len(obstacle.position)))
        angle = np.linspace(0, 2 * np.pi, 60)
        ring = centre + obstacle.safe_distance * np.stack([np.cos(angle), np.sin(angle), 0 * angle], axis=1)
        ax.plot(*centre[:dims, None], "x", color="tab:red")
        ax.plot(*ring.T[:dims], ":", color="tab:red", lw=1)


def _scene_figure(run: Run, geometry: list[dict[str, Any]], width: float, title_room: float,
                  dpi: int = FIGURE_DPI) -> tuple[Figure, Axes, int]:
    """A figure ``width`` inches wide whose axes fit every configuration and obstacle (equal scales in the plane)."""
    assert run.scenario is not None
    spatial = run.scenario.scenario.spec.screw_system == "spatial"
    dims = 3 if spatial else 2
    parts = [np.concatenate(g["arms"] + g["vehicles"] + [np.reshape(g["grasps"], (-1, 3))] +
                            [np.reshape(g["object"] if g["object"] is not None else [], (-1, 3))]) for g in geometry]
    for obstacle in run.scenario.scenario.spec.obstacles:
        centre = np.array(list(obstacle.position) + [0.0] * (3 - len(obstacle.position)))
        parts.append(np.array([centre - obstacle.safe_distance, centre + obstacle.safe_distance]))
    points = np.concatenate(parts)
    low, high = points.min(axis=0) - 0.5, points.max(axis=0) + 0.5
    ratio = (high[1] - low[1]) / (high[0] - low[0])
    height = width * 0.8 if spatial else min(max(width * ratio, 0.35 * width), 1.2 * width) + title_room
    figure = plt.figure(figsize=(width, height), dpi=dpi)
    ax = figure.add_subplot(projection="3d" if spatial else None)
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if spatial:
        ax.set_zlim(low[2], high[2])
        ax.set_zlabel("z [m]")
        ax.set_box_aspect(high - low)   # equal scales on the three axes
    else:
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    _draw_obstacles(ax, run.scenario, dims)
    return figure, ax, dims


def plot_scene(run: Run, kinematics: Kinematics | None, path: Path, count: int = SCENE_SNAPSHOTS) -> Path | None:
    """The scene at ``count`` evenly spread instants in one picture, one colour per instant."""
    if run.scenario is None or kinematics is None:
        return None
    rows = _subsample(kinematics.times.size, count)
    geometry = [scene_geometry(run.scenario, q) for q in kinematics.positions[rows]]
    figure, ax, dims = _scene_figure(run, geometry, 9.0, title_room=0.9)
    colours = plt.get_cmap(SNAPSHOT_COLOURS)(np.linspace(0.0, 0.85, len(rows)))
    for row, g, colour in zip(rows, geometry, colours):
        _draw_scene(ax, g, dims, 0.9, colour, label=f"t = {kinematics.times[row]:.1f} s")
    ax.set_title("scene at several instants\nvehicle outlines, arms with joints, square: task frame / object "
                 "(lines to it: grasps)", fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), title="sim time", title_fontsize=8,
              frameon=False)
    _margins(figure, top=0.75, right=1.3)
    return _save(figure, path)


def animate(run: Run, kinematics: Kinematics | None, path: Path, frames: int = ANIMATION_FRAMES) -> Path | None:
    """A GIF of the whole run: ``frames`` subsampled instants at ANIMATION_FPS.

    The axes are drawn once; each frame blits the scene onto that background (Pillow writes the GIF).
    """
    if run.scenario is None or kinematics is None:
        return None
    rows = _subsample(kinematics.times.size, frames)
    geometry = [scene_geometry(run.scenario, q) for q in kinematics.positions[rows]]
    figure, ax, dims = _scene_figure(run, geometry, ANIMATION_WIDTH, title_room=0.4, dpi=ANIMATION_DPI)
    _margins(figure, top=0.4, bottom=0.5, left=0.7)
    clock = figure.text(0.5, 1 - 0.25 / figure.get_size_inches()[1], "", ha="center", va="center")
    canvas = figure.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(figure.bbox)
    images: list[Image.Image] = []
    palette: Image.Image | None = None   # the first frame's colours, shared by every frame
    for row, g in zip(rows, geometry):
        canvas.restore_region(background)
        artists = _draw_scene(ax, g, dims, 1.0)
        clock.set_text(f"sim time {kinematics.times[row]:.2f} s")
        for artist in artists + [clock]:
            ax.draw_artist(artist)
        width, height = canvas.get_width_height()
        frame = Image.frombuffer("RGBA", (width, height), bytes(canvas.buffer_rgba()), "raw", "RGBA", 0, 1)
        frame = frame.convert("RGB")
        palette = palette or frame.quantize(colors=64, method=Image.Quantize.FASTOCTREE)
        images.append(frame.quantize(palette=palette, dither=Image.Dither.NONE))
        for artist in artists:
            artist.remove()
    plt.close(figure)
    images[0].save(path, save_all=True, append_images=images[1:], duration=1000 // ANIMATION_FPS, loop=0)
    return path


# ---------------------------------------------------------------------------------------------- report


@dataclass
class Review:
    """What :func:`review` wrote."""

    output: Path
    kpis: list[Kpi]
    images: dict[str, Path] = field(default_factory=dict)   # caption → file
    report: Path | None = None
    kpi_json: Path | None = None
    warnings: list[str] = field(default_factory=list)        # what makes the bag suspect


def kpis_json(run: Run, kpis: Sequence[Kpi]) -> dict[str, Any]:
    """The JSON document of a run's KPIs."""
    return {
        "bag": str(run.bag),
        "complete": run.complete,
        "scenario": run.scenario.scenario.file if run.scenario is not None else None,
        "topics": run.topic_counts,
        "not_recorded": [t for t in SUITE_TOPICS if not run.recorded(t)],
        "warnings": run.warnings,
        "kpis": {kpi.name: kpi.to_json() for kpi in kpis},
    }


def _image_tag(path: Path, output: Path, caption: str) -> str:
    """An <img> embedding ``path`` as a data URI; ``data-file`` names the file it embeds."""
    kind = "gif" if path.suffix == ".gif" else "png"
    data = base64.b64encode(path.read_bytes()).decode()
    relative = path.relative_to(output).as_posix()
    return (f'<figure><img src="data:image/{kind};base64,{data}" data-file="{html.escape(relative)}" '
            f'alt="{html.escape(caption)}"><figcaption>{html.escape(caption)} '
            f'(<a href="{html.escape(relative)}">{html.escape(relative)}</a>)</figcaption></figure>')


def _kpi_html(kpis: Sequence[Kpi]) -> str:
    rows = "".join(f"<tr><td>{html.escape(k.name)}</td><td>{format_value(k.value)}</td><td>{html.escape(k.unit)}</td>"
                   f"<td>{html.escape(k.description)}</td><td>{html.escape(k.note)}</td></tr>" for k in kpis)
    return f"<table><tr><th>KPI</th><th>value</th><th>unit</th><th>definition</th><th>note</th></tr>{rows}</table>"


STYLE = ("body{font-family:sans-serif;margin:2em;max-width:1300px}table{border-collapse:collapse}"
         "td,th{border:1px solid #ccc;padding:3px 8px;font-size:13px;text-align:left}"
         "img{max-width:100%}figure{margin:1.5em 0}")


def write_html(path: Path, title: str, sections: Sequence[tuple[str, str]]) -> Path:
    """A self-contained HTML page of (heading, HTML body) sections."""
    body = "".join(f"<h2>{html.escape(heading)}</h2>{content}" for heading, content in sections)
    path.write_text(f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
                    f"<style>{STYLE}</style></head><body><h1>{html.escape(title)}</h1>{body}</body></html>",
                    encoding="utf-8")
    return path


def review(path: str | Path, output: str | Path | None = None, scenario: str | Path | None = None,
           animation: bool = True) -> Review:
    """Review one bag: KPIs (``kpis.json``, ``kpis.md``), PNG plots, scene picture, GIF and ``report.html``."""
    run = load_run(path, scenario)
    out = Path(output) if output is not None else default_output(run.bag)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ReviewError(f"{out}: cannot create the output folder: {error.strerror}") from None
    kinematics = run_kinematics(run)
    task = task_errors(run, kinematics)
    kpis = compute_kpis(run, kinematics)
    result = Review(out, kpis, warnings=run.warnings)
    result.kpi_json = out / "kpis.json"
    result.kpi_json.write_text(json.dumps(kpis_json(run, kpis), indent=2), encoding="utf-8")
    (out / "kpis.md").write_text(kpi_table(kpis) + "\n", encoding="utf-8")
    makers: list[tuple[str, Callable[[Path], Path | None], str]] = [
        ("task variables and errors", lambda p: plot_task(run, task, p), "task.png"),
        ("joint positions and velocities", lambda p: plot_joints(run, p), "joints.png"),
        ("paths", lambda p: plot_trajectories(run, kinematics, p), "trajectories.png"),
        ("scene at several instants", lambda p: plot_scene(run, kinematics, p), "scene.png"),
        ("guidance status", lambda p: plot_guidance(run, p), "guidance.png"),
    ]
    if animation:
        makers.append(("animation of the run", lambda p: animate(run, kinematics, p), "animation.gif"))
    with plt.rc_context(PLOT_STYLE):
        for caption, make, name in makers:
            written = make(out / name)
            if written is not None:
                result.images[caption] = written
    missing = [t for t in SUITE_TOPICS if not run.recorded(t)]
    summary = (f"<p>bag <code>{html.escape(str(run.bag))}</code> ({'complete' if run.complete else 'truncated'}), "
               f"scenario: {html.escape(run.scenario.scenario.file) if run.scenario else 'unknown (no scene pictures)'}"
               f"</p><p>not recorded: {html.escape(', '.join(missing) or 'nothing')}</p>")
    summary += "".join(f"<p><strong>warning:</strong> {html.escape(w)}</p>" for w in run.warnings)
    figures = "".join(_image_tag(p, out, caption) for caption, p in result.images.items())
    result.report = write_html(out / "report.html", f"Run review: {run_name(run.bag)}",
                               [("Run", summary), ("KPIs", _kpi_html(kpis)), ("Figures", figures)])
    return result


# ---------------------------------------------------------------------------------------------- compare


def kpi_differences(first: Sequence[Kpi], second: Sequence[Kpi]) -> dict[str, dict[str, Any]]:
    """Per KPI: value of A, value of B and B − A (None when either is missing)."""
    by_name = {kpi.name: kpi for kpi in second}
    out = {}
    for a in first:
        b = by_name.get(a.name)
        b_value = b.value if b is not None else None
        difference = b_value - a.value if a.value is not None and b_value is not None else None
        out[a.name] = {"a": a.value, "b": b_value, "b_minus_a": difference, "unit": a.unit}
    return out


def _plot_compare(runs: Sequence[tuple[str, Run, TaskErrors | None]], path: Path) -> Path | None:
    """Task error norm and max |joint velocity| over sim time of both runs."""
    figure, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    drawn = False
    for (label, run, task), style in zip(runs, ("-", "--")):
        if task is not None:
            axes[0].plot(task.times, _error_norm(task.errors), style, lw=0.9, label=label)
            drawn = True
        if run.joints is not None:
            speeds = np.nanmax(np.abs(run.joints.velocities), axis=1)
            axes[1].plot(run.joints.stamps, speeds, style, lw=0.9, label=label)
            drawn = True
        for switch in run.switches:
            axes[1].axvline(switch.time, ls=":", color="k", lw=0.8)
    if not drawn:
        plt.close(figure)
        return None
    axes[0].set_ylabel("task error norm [m or rad]")
    axes[1].set_ylabel("max |joint velocity|\n[m/s or rad/s]")
    axes[1].set_xlabel("sim time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=8, loc=LEGEND_LOCATION)
    axes[0].set_title("A (solid) vs B (dashed); dotted: state switches")
    _margins(figure, top=0.4)
    return _save(figure, path)


def compare(first: str | Path, second: str | Path, output: str | Path,
            scenario: str | Path | None = None) -> tuple[Path, dict[str, dict[str, Any]]]:
    """Compare two bags: ``compare.json`` (KPIs and B − A), ``compare.png`` and ``compare.html``."""
    out = Path(output)
    runs, kpis = [], []
    for label, path in (("A", first), ("B", second)):
        run = load_run(path, scenario)
        kinematics = run_kinematics(run)
        runs.append((f"{label}: {run_name(run.bag)}", run, task_errors(run, kinematics)))
        kpis.append(compute_kpis(run, kinematics))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ReviewError(f"{out}: cannot create the output folder: {error.strerror}") from None
    differences = kpi_differences(kpis[0], kpis[1])
    document = {"a": str(runs[0][1].bag), "b": str(runs[1][1].bag), "kpis": differences}
    (out / "compare.json").write_text(json.dumps(document, indent=2), encoding="utf-8")
    rows = "".join(f"<tr><td>{html.escape(name)}</td><td>{format_value(d['a'])}</td><td>{format_value(d['b'])}</td>"
                   f"<td>{format_value(d['b_minus_a'])}</td><td>{html.escape(d['unit'])}</td></tr>"
                   for name, d in differences.items())
    table = f"<table><tr><th>KPI</th><th>A</th><th>B</th><th>B − A</th><th>unit</th></tr>{rows}</table>"
    with plt.rc_context(PLOT_STYLE):
        plot = _plot_compare(runs, out / "compare.png")
    warnings = "".join(f"<p><strong>warning ({label[0]}):</strong> {html.escape(w)}</p>"
                       for label, run, _task in runs for w in run.warnings)
    sections = [("Runs", f"<p>A: <code>{html.escape(document['a'])}</code><br>B: <code>{html.escape(document['b'])}</code>"
                         f"</p>{warnings}"),
                ("KPI differences", table)]
    if plot is not None:
        sections.append(("Overlay", _image_tag(plot, out, "task error and joint speed, A vs B")))
    write_html(out / "compare.html", "Run comparison", sections)
    return out, differences


def format_differences(differences: dict[str, dict[str, Any]]) -> str:
    """The KPI differences as a Markdown table."""
    lines = ["| KPI | A | B | B − A | unit |", "|---|---|---|---|---|"]
    lines += [f"| {name} | {format_value(d['a'])} | {format_value(d['b'])} | {format_value(d['b_minus_a'])} | {d['unit']} |"
              for name, d in differences.items()]
    return "\n".join(lines)

