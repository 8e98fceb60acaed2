"""Review of a recorded run: arrays, KPIs, plots, scene pictures, animation and an HTML report.

:func:`load_run` reads a bag folder, an MCAP file or a run folder (``<run>/bag``)
sequentially, so a bag whose recorder was killed reviews up to its last
complete chunk. Messages are decoded by rclpy when the recorded schema is the
installed definition, else by mcap-ros2-support from the ``ros2msg`` schema
stored in the bag, and read field by field by name: a field or a topic the
bag does not hold is reported as "not recorded", never a crash.

Time bases:

- *sim time* is ``header.stamp`` of each message (the sim's clock); every plot
  and every KPI time uses it;
- *log time* is the recorder's reception stamp. The real-time factor is the
  sim-time span of ``/uvms/joint_states`` divided by its log-time span; it is
  reported unavailable when the log times are themselves sim time (recorder
  under ``use_sim_time``: log time equal to the header stamps).

With the scenario (``--scenario`` or the path the ``/uvms/active_chain``
message names) the recorded joints are run through the scene's forward
kinematics: end-effector and grasp errors (closure errors of the task and
grasp circuits with the desired virtual-chain values of
``/uvms/task_reference``), the closure residual of the recorded joints,
vehicle travel, and the scene pictures and animation.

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

from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from PIL import Image  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402

from uvms_mission.bag import (  # noqa: E402
    BagError,
    UnknownMessageTypeError,
    messages_with_schemas,
    mcap_file,
    message_definition,
)
from uvms_mission.scenario import ScenarioError, load_scenario  # noqa: E402
from uvms_mission.scene_builder import BuiltScene, build_scene  # noqa: E402

JOINT_STATES = "/uvms/joint_states"
REFERENCE_JOINT_STATES = "/uvms/reference_joint_states"
TASK_REFERENCE = "/uvms/task_reference"
ACTIVE_CHAIN = "/uvms/active_chain"
OPERATING_STATE = "/uvms/operating_state"
GUIDANCE_STATUS = "/uvms/guidance_status"
SUITE_TOPICS = (JOINT_STATES, REFERENCE_JOINT_STATES, TASK_REFERENCE, ACTIVE_CHAIN, OPERATING_STATE, GUIDANCE_STATUS)
JOINT_STATE_TOPICS = (JOINT_STATES, REFERENCE_JOINT_STATES, TASK_REFERENCE)
STATUS_FIELDS = ("solve_time", "condition_number", "closure_residual", "task_error", "velocity_residual", "flags")
# ActiveChain fields that may name the scenario file (the message may gain one).
SCENARIO_FIELDS = ("scenario_path", "scenario_file", "scenario")
# SystemOperatingState constants.
STATE_NAMES = {0: "stationary", 1: "mobile", 2: "joint_fault", 3: "collision_avoidance", 4: "hold", 5: "cooperative"}
MCAP_MAGIC = b"\x89MCAP0\r\n"
NANOSECONDS = 1e-9
SWITCH_WINDOW = 0.05          # s: velocity jumps are looked for this close to a switch
MOVING_SPEED = 0.01           # m/s: a vehicle faster than this is moving
MOVING_RATE = 0.01            # rad/s: ... or turning faster than this
SIM_LOG_TOLERANCE = 1e-3      # s: log times this close to the stamps are sim time
SCENE_SNAPSHOTS = 6
LOG_SCALE_SPAN = 10.0         # a status series spanning more than this ratio is plotted on a log scale
FLAT_SPAN = 1e-6              # a y range under this fraction of its centre value is "constant"
FLAT_FLOOR = 1e-9             # ... or under this absolute span (m, rad, s)
PLOT_STYLE = {"axes.formatter.useoffset": False}   # tick labels show values, never "1e-15+2e-3"
ANIMATION_FRAMES = 60
ANIMATION_FPS = 10
ANIMATION_DPI = 80
FIGURE_DPI = 110
PNG_COMPRESSION = 1           # zlib level: fast to write; the files stay well under a megabyte
LEGEND_LOCATION = "upper right"   # fixed: "best" costs seconds on 4500-sample lines
VEHICLE_TAIL = 1.0            # m: hull drawn this far behind the vehicle reference point
VEHICLE_HALF_WIDTH = 0.6      # m: hull half width beyond the outermost arm mount


class ReviewError(Exception):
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
    complete: bool
    topic_counts: dict[str, int]
    series: dict[str, JointSeries]                  # topic → series, recorded JointState topics only
    status: dict[str, np.ndarray]                   # "time" and STATUS_FIELDS present in the bag
    state_times: np.ndarray                         # sim times of the operating-state messages
    state_labels: list[dict[str, str]]              # system → state name, per message
    switches: list[Switch]
    subchain_of: dict[str, str]                     # variable → sub-chain (from the active chain)
    scenario_hint: str | None                       # scenario path the active chain names
    scenario: BuiltScene | None = None

    @property
    def joints(self) -> JointSeries | None:
        """The actual joint states."""
        return self.series.get(JOINT_STATES)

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


def load_run(path: str | Path, scenario: str | Path | None = None) -> Run:
    """Read a bag into a :class:`Run`; ``scenario`` overrides the scenario the active chain names.

    Raises :class:`ReviewError` for a missing or unreadable bag or one without any suite topic.
    """
    file = resolve_bag(path)
    try:
        counts: Counter[str] = Counter()
        rows: dict[str, list[tuple[float, float, Any]]] = {topic: [] for topic in SUITE_TOPICS}
        for record, message in _decode(file, set(SUITE_TOPICS), counts):
            log = record.log_time * NANOSECONDS
            rows[record.topic].append((_stamp(message, log), log, message))
    except BagError as error:
        raise ReviewError(f"{file}: {error}") from None
    rows = {topic: found for topic, found in rows.items() if found}
    if not rows:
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
        hint = next((str(getattr(last, f)) for f in SCENARIO_FIELDS if getattr(last, f, "")), None)
    run = Run(file, _is_complete(file), dict(counts), series, status, state_times, state_labels,
              _switches(state_times, state_labels), subchain_of, hint)
    chosen = scenario if scenario is not None else _find_scenario(hint)
    if chosen is not None:
        run.scenario = open_scenario(chosen)
        joints = run.joints
        real = [v for c in run.scenario.scenario.chains if not c.virtual for v in c.spec.variables]
        absent = [v for v in real if joints is not None and v not in joints.names]
        if absent:
            raise ReviewError(f"scenario {chosen} does not match {file}: {JOINT_STATES} lacks its joints "
                              f"{', '.join(absent[:6])}{' ...' if len(absent) > 6 else ''} (pass the right --scenario)")
    return run


def _is_complete(file: Path) -> bool:
    """Whether the MCAP file was closed (it ends with the closing magic; a killed recorder's does not)."""
    with open(file, "rb") as stream:
        stream.seek(0, os.SEEK_END)
        if stream.tell() < 2 * len(MCAP_MAGIC):
            return False
        stream.seek(-len(MCAP_MAGIC), os.SEEK_END)
        return stream.read() == MCAP_MAGIC


def _decode(file: Path, topics: set[str], counts: Counter[str]) -> Iterable[tuple[Any, Any]]:
    """Decoded messages of ``topics`` (other topics are only counted into ``counts``, not decoded).

    A topic whose recorded schema equals the installed definition of its type
    is decoded by rclpy (C, fast); any other (a bag recorded before a message
    gained fields, a type not installed) by mcap-ros2-support from the schema.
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
    """Forward kinematics of the recorded joints, tick by tick of ``/uvms/joint_states``."""

    times: np.ndarray
    closure: np.ndarray                  # (T, circuits) max |closure error| of the recorded joints
    ee_position: np.ndarray              # (T, circuits) position error with desired virtual values (m), NaN off
    ee_orientation: np.ndarray           # (T, circuits) orientation error (rad)
    closing: list[str]                   # closing chain of every circuit
    roles: dict[str, str]                # chain → role
    vehicles: dict[str, np.ndarray]      # vehicle chain → (T, 4, 4) poses
    missing: list[str]                   # scene variables the bag did not record


def chain_roles(built: BuiltScene) -> dict[str, str]:
    """Role (vehicle, arm, task, grasp, obstacle, error) of every sub-chain."""
    return {name: built.scene.chain(name).role.value for name in built.scene.chain_names}


def _scene_columns(built: BuiltScene, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """(scene columns, series columns) of the scene variables a series holds."""
    index = {name: k for k, name in enumerate(names)}
    pairs = [(column, index[name]) for column, name in enumerate(built.variables) if name in index]
    return np.array([p[0] for p in pairs], dtype=int), np.array([p[1] for p in pairs], dtype=int)


def _matched_rows(times: np.ndarray, other: np.ndarray) -> np.ndarray:
    """For every time, the row of ``other`` with the same stamp (nearest within half a tick), or -1."""
    if other.size == 0:
        return np.full(times.shape, -1)
    order = np.argsort(other)
    sorted_other = other[order]
    tick = float(np.median(np.diff(times))) if times.size > 1 else 1.0
    position = np.clip(np.searchsorted(sorted_other, times), 1, max(1, sorted_other.size - 1))
    left = np.clip(position - 1, 0, sorted_other.size - 1)
    right = np.clip(position, 0, sorted_other.size - 1)
    nearest = np.where(np.abs(sorted_other[left] - times) <= np.abs(sorted_other[right] - times), left, right)
    matched = order[nearest]
    return np.where(np.abs(other[matched] - times) <= 0.5 * tick, matched, -1)


def _set_row(q: np.ndarray, columns: np.ndarray, values: np.ndarray) -> None:
    finite = np.isfinite(values)
    q[columns[finite]] = values[finite]


def run_kinematics(run: Run) -> Kinematics | None:
    """FK of every recorded tick, or None without scenario or joint states."""
    built, joints = run.scenario, run.joints
    if built is None or joints is None:
        return None
    scene = built.scene
    roles = chain_roles(built)
    closing = list(scene.closing_chains)
    rows = list(scene.system.rows)
    rotation_rows = [k for k, row in enumerate(rows) if row < 3]
    position_rows = [k for k, row in enumerate(rows) if row >= 3]
    scene_cols, joint_cols = _scene_columns(built, joints.names)
    missing = sorted(set(built.variables) - set(joints.names))
    virtual = {built.scene_name[v] for c in built.scenario.chains if c.virtual for v in c.spec.variables}
    desired = run.series.get(TASK_REFERENCE)
    if desired is not None:
        desired_scene, desired_cols = _scene_columns(built, desired.names)
        keep = np.array([scene.variables[c] in virtual for c in desired_scene], dtype=bool)
        desired_scene, desired_cols = desired_scene[keep], desired_cols[keep]
        desired_row = _matched_rows(joints.stamps, desired.stamps)
    ee_circuits = [k for k, name in enumerate(closing) if roles[name] in ("task", "grasp")]
    vehicle_chains = [name for name, role in roles.items() if role == "vehicle"]
    count = joints.stamps.size
    closure = np.full((count, len(closing)), np.nan)
    ee_position = np.full((count, len(closing)), np.nan)
    ee_orientation = np.full((count, len(closing)), np.nan)
    vehicles = {name: np.empty((count, 4, 4)) for name in vehicle_chains}
    start = scene.positions.copy()
    try:
        for k in range(count):
            q = start.copy()
            _set_row(q, scene_cols, joints.positions[k, joint_cols])
            scene.set_positions(q)
            for name in vehicle_chains:
                vehicles[name][k] = scene.link_pose(name)
            if closing and not missing:
                closure[k] = np.max(np.abs(scene.closure_errors()), axis=1)
            if desired is not None and ee_circuits and desired_row[k] >= 0:
                _set_row(q, desired_scene, desired.positions[desired_row[k], desired_cols])
                scene.set_positions(q)
                errors = scene.closure_errors()[ee_circuits]
                ee_position[k, ee_circuits] = np.linalg.norm(errors[:, position_rows], axis=1)
                ee_orientation[k, ee_circuits] = np.max(np.abs(errors[:, rotation_rows]), axis=1)
    finally:
        scene.set_positions(start)
    return Kinematics(joints.stamps, closure, ee_position, ee_orientation, closing, roles, vehicles, missing)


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


def scene_positions(run: Run, rows: Iterable[int]) -> list[np.ndarray]:
    """Scene position vectors of the given rows of ``/uvms/joint_states``."""
    built, joints = run.scenario, run.joints
    assert built is not None and joints is not None
    scene_cols, joint_cols = _scene_columns(built, joints.names)
    start = built.scene.positions.copy()
    out = []
    for k in rows:
        q = start.copy()
        _set_row(q, scene_cols, joints.positions[k, joint_cols])
        out.append(q)
    return out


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


def task_errors(run: Run) -> tuple[np.ndarray, list[str], np.ndarray] | None:
    """(sim times, names, desired − actual per task-reference message and variable) or None if not recorded."""
    desired, joints = run.series.get(TASK_REFERENCE), run.joints
    if desired is None or joints is None:
        return None
    rows = _matched_rows(desired.stamps, joints.stamps)
    names = [name for name in desired.names if name in joints.names]
    actual = np.full((desired.stamps.size, len(names)), np.nan)
    valid = rows >= 0
    columns = [joints.column(name) for name in names]
    actual[valid] = joints.positions[rows[valid]][:, columns]
    wanted = desired.positions[:, [desired.column(name) for name in names]]
    return desired.stamps, names, wanted - actual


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
    kpis += _task_kpis(run)
    kpis += _kinematic_kpis(run, kinematics)
    kpis += _switch_kpis(run)
    kpis += _status_kpis(run)
    kpis.append(_real_time_factor(run))
    return kpis


def _task_kpis(run: Run) -> list[Kpi]:
    result = task_errors(run)
    description = "norm over the primary variables of desired (/uvms/task_reference) minus actual (/uvms/joint_states)"
    if result is None:
        note = _missing(f"{TASK_REFERENCE} or {JOINT_STATES}")
        return [Kpi("task_error_max", None, "m|rad", description, note), Kpi("task_error_rms", None, "m|rad", description, note)]
    _times, names, errors = result
    norm = _error_norm(errors)
    per_variable = {name: _max(np.abs(errors[:, k])) for k, name in enumerate(names)}
    return [Kpi("task_error_max", _max(norm), "m|rad", "max over time of the " + description, detail=per_variable),
            Kpi("task_error_rms", _rms(norm), "m|rad", "RMS over time of the " + description)]


def _kinematic_kpis(run: Run, kinematics: Kinematics | None) -> list[Kpi]:
    names = [("ee_position_error_max", "m"), ("ee_position_error_rms", "m"), ("ee_orientation_error_max", "rad"),
             ("grasp_position_error_max", "m"), ("grasp_orientation_error_max", "rad"),
             ("closure_residual_fk_max", "m|rad"), ("vehicle_travel", "m"), ("vehicle_time_moving", "s")]
    descriptions = {
        "ee_position_error_max": "max end-effector position error by FK (recorded joints vs desired task/grasp chains)",
        "ee_position_error_rms": "RMS end-effector position error by FK",
        "ee_orientation_error_max": "max end-effector orientation error by FK",
        "grasp_position_error_max": "max position error of the grasp circuits by FK",
        "grasp_orientation_error_max": "max orientation error of the grasp circuits by FK",
        "closure_residual_fk_max": "max |closure error| of every circuit by FK of the recorded joints",
        "vehicle_travel": "path length of the vehicle reference points (sum over vehicles)",
        "vehicle_time_moving": f"sim time any vehicle moves faster than {MOVING_SPEED} m/s or {MOVING_RATE} rad/s",
    }
    if kinematics is None:
        note = "needs the scenario (--scenario) and " + JOINT_STATES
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
        "closure_residual_fk_max": f"not computed: {JOINT_STATES} misses {kinematics.missing}" if kinematics.missing else "",
    }
    notes["ee_position_error_rms"] = notes["ee_orientation_error_max"] = notes["ee_position_error_max"]
    notes["grasp_orientation_error_max"] = notes["grasp_position_error_max"]
    if values["ee_position_error_max"] is None and ee:
        notes["ee_position_error_max"] = notes["ee_position_error_rms"] = _missing(TASK_REFERENCE)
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
    """Max |Δ velocity| between consecutive joint-state samples ending within SWITCH_WINDOW of ``time``."""
    later = np.nonzero(np.abs(joints.stamps[1:] - time) <= SWITCH_WINDOW)[0] + 1
    if later.size == 0:
        return None
    jumps = np.abs(joints.velocities[later] - joints.velocities[later - 1])
    return _max(jumps)


def _switch_kpis(run: Run) -> list[Kpi]:
    if not run.recorded(OPERATING_STATE):
        note = _missing(OPERATING_STATE)
        return [Kpi("state_switches", None, "", "operating-state changes", note),
                Kpi("velocity_jump_at_switch_max", None, "m/s|rad/s", "max joint-velocity jump at a switch", note)]
    switches = [{"time": s.time, "system": s.system, "from": s.before, "to": s.after} for s in run.switches]
    jumps = [velocity_jump(run.joints, s.time) if run.joints is not None else None for s in run.switches]
    for entry, jump in zip(switches, jumps):
        entry["velocity_jump"] = jump
    known = [j for j in jumps if j is not None]
    note = "" if run.switches else "no switch"
    if run.switches and run.joints is None:
        note = _missing(JOINT_STATES)
    return [Kpi("state_switches", len(run.switches), "", "operating-state changes (times in detail)", detail=switches),
            Kpi("velocity_jump_at_switch_max", max(known) if known else None, "m/s|rad/s",
                f"max |Δ joint velocity| between consecutive {JOINT_STATES} samples within ±{SWITCH_WINDOW} s of a switch",
                note)]


def _status_kpis(run: Run) -> list[Kpi]:
    status = run.status
    specs = [("solve_time_median", "ms", "solve_time", lambda v: float(np.median(v)) * 1e3, "median guidance solve time"),
             ("solve_time_p99", "ms", "solve_time", lambda v: float(np.percentile(v, 99)) * 1e3,
              "99th percentile of the guidance solve time (linear interpolation)"),
             ("condition_number_max", "", "condition_number", lambda v: float(np.max(v)), "max condition number of N_s"),
             ("closure_residual_max", "m|rad", "closure_residual", lambda v: float(np.max(v)),
              "max closure residual reported by guidance")]
    kpis = []
    for name, unit, source, reduce, description in specs:
        values = _finite(status.get(source, np.array([])))
        note = "" if values.size else _missing(f"{GUIDANCE_STATUS}.{source}")
        kpis.append(Kpi(name, reduce(values) if values.size else None, unit, description, note))
    return kpis


def _real_time_factor(run: Run) -> Kpi:
    description = f"sim-time span / log-time span of {JOINT_STATES}"
    joints = run.joints
    if joints is None or joints.stamps.size < 2:
        return Kpi("real_time_factor", None, "", description, _missing(JOINT_STATES))
    if np.median(np.abs(joints.log_times - joints.stamps)) < SIM_LOG_TOLERANCE:
        return Kpi("real_time_factor", None, "", description, "not measurable: the recorder logged in sim time")
    wall = float(joints.log_times[-1] - joints.log_times[0])
    sim = float(joints.stamps[-1] - joints.stamps[0])
    return Kpi("real_time_factor", sim / wall if wall > 0 else None, "", description)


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
    """(title, variables, unit) groups for plotting: by sub-chain and unit when known."""
    built = run.scenario
    unit_of: dict[str, str] = {}
    chain_of: dict[str, str] = dict(run.subchain_of)
    if built is not None:
        revolute = dict(zip(built.scene.variables, built.scene.revolute_mask.tolist()))
        for name in names:
            if name in built.scene_name:
                unit_of[name] = "rad" if revolute[built.scene_name[name]] else "m"
                chain_of[name] = built.scene_name[name].split(".")[0]
    groups: dict[tuple[str, str], list[str]] = {}
    for name in names:
        key = (chain_of.get(name, name), unit_of.get(name, "m or rad"))
        groups.setdefault(key, []).append(name)
    return [(chain, members, unit) for (chain, unit), members in groups.items()]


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


def _margins(figure: Figure, top: float = 0.7, bottom: float = 0.55, left: float = 1.0) -> None:
    """Fixed margins in inches (top room for the state legend); cheaper than tight_layout."""
    width, height = figure.get_size_inches()
    figure.subplots_adjust(left=left / width, right=1 - 0.25 / width, bottom=bottom / height, top=1 - top / height,
                           hspace=0.3, wspace=0.3)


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


def plot_task(run: Run, path: Path) -> Path | None:
    """Desired vs actual task variables (left) and their errors (right) over sim time."""
    result = task_errors(run)
    if result is None:
        return None
    times, names, errors = result
    if not names:
        return None
    desired, joints = run.series[TASK_REFERENCE], run.joints
    groups = variable_groups(run, names)
    figure, axes = plt.subplots(len(groups), 2, figsize=(12, 2.4 * len(groups) + 0.8), squeeze=False, sharex=True)
    for row, (title, members, unit) in enumerate(groups):
        for name in members:
            line, = axes[row, 0].plot(times, desired.positions[:, desired.column(name)], "--", lw=1.2, label=f"{name} desired")
            axes[row, 0].plot(joints.stamps, joints.positions[:, joints.column(name)], color=line.get_color(), lw=0.9,
                              label=f"{name} actual")
            axes[row, 1].plot(times, errors[:, names.index(name)], color=line.get_color(), lw=0.9, label=name)
        axes[row, 0].set_ylabel(f"{title} [{unit}]")
        axes[row, 1].set_ylabel(f"{title} error [{unit}]")
        axes[row, 0].legend(fontsize=7, ncol=2, loc=LEGEND_LOCATION)
        axes[row, 1].legend(fontsize=7, loc=LEGEND_LOCATION)
        for column in range(2):
            _shade_states(axes[row, column], run, float(times[-1]))
            axes[row, column].grid(alpha=0.3)
    axes[0, 0].set_title("task variables: desired (dashed) and actual")
    axes[0, 1].set_title("task error: desired − actual")
    return _finish_time_figure(figure, axes, run, path)


def _finish_time_figure(figure: Any, axes: Any, run: Run, path: Path) -> Path:
    """Label the bottom row's time axes, add the state legend and margins, and save."""
    for ax in axes[-1]:
        ax.set_xlabel("sim time [s]")
    _state_legend(figure, run)
    _margins(figure)
    return _save(figure, path)


def plot_joints(run: Run, path: Path) -> Path | None:
    """Every real joint's position and velocity, reference (dashed) and actual, with state episodes."""
    joints = run.joints
    if joints is None:
        return None
    reference = run.series.get(REFERENCE_JOINT_STATES)
    built = run.scenario
    names = joints.names
    if built is not None:
        virtual = {v for c in built.scenario.chains if c.virtual for v in c.spec.variables}
        names = [n for n in names if n not in virtual]
    if not names:
        return None
    groups = variable_groups(run, names)
    figure, axes = plt.subplots(len(groups), 2, figsize=(12, 2.3 * len(groups) + 0.8), squeeze=False, sharex=True)
    end = float(joints.stamps[-1])
    for row, (title, members, unit) in enumerate(groups):
        for column, (attribute, label) in enumerate((("positions", unit), ("velocities", f"{unit}/s"))):
            ax = axes[row, column]
            for name in members:
                line, = ax.plot(joints.stamps, getattr(joints, attribute)[:, joints.column(name)], lw=0.9, label=name)
                if reference is not None and name in reference.names:
                    ax.plot(reference.stamps, getattr(reference, attribute)[:, reference.column(name)], "--",
                            color=line.get_color(), lw=0.9)
            ax.set_ylabel(f"{title} [{label}]")
            ax.grid(alpha=0.3)
            _shade_states(ax, run, end)
        axes[row, 0].legend(fontsize=7, ncol=3, loc=LEGEND_LOCATION)
    reference_note = " (dashed: reference)" if reference is not None else " (reference not recorded)"
    axes[0, 0].set_title("joint positions" + reference_note)
    axes[0, 1].set_title("joint velocities" + reference_note)
    return _finish_time_figure(figure, axes, run, path)


def plot_guidance(run: Run, path: Path) -> Path | None:
    """Guidance solve time, condition number, closure residual and task error over sim time."""
    status = run.status
    panels = [(name, label, scale) for name, label, scale in (
        ("solve_time", "solve time [ms]", "linear"), ("condition_number", "condition number of N_s", "log"),
        ("closure_residual", "closure residual [m|rad]", "log"), ("task_error", "task error [m|rad]", "log"))
        if name in status]
    if not panels:
        return None
    figure, axes = plt.subplots(len(panels), 1, figsize=(10, 2.2 * len(panels) + 0.6), sharex=True, squeeze=False)
    for ax, (name, label, scale) in zip(axes[:, 0], panels):
        values = status[name] * (1e3 if name == "solve_time" else 1.0)
        ax.plot(status["time"], values, lw=0.8)
        positive = values[values > 0]
        if scale == "log" and positive.size and positive.max() > LOG_SCALE_SPAN * positive.min():
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        _shade_states(ax, run, float(status["time"][-1]))
    axes[0, 0].set_title("guidance status")
    axes[-1, 0].set_xlabel("sim time [s]")
    _state_legend(figure, run)
    _margins(figure)
    return _save(figure, path)


def plot_trajectories(run: Run, kinematics: Kinematics | None, path: Path) -> Path | None:
    """Vehicle, end-effector and object paths (plane, or a 3D view for spatial scenes)."""
    if kinematics is None or run.scenario is None:
        return None
    spatial = run.scenario.scenario.spec.screw_system == "spatial"
    rows = _subsample(kinematics.times.size, 400)
    geometry = [scene_geometry(run.scenario, q) for q in scene_positions(run, rows)]
    figure = plt.figure(figsize=(8, 7))
    ax = figure.add_subplot(projection="3d" if spatial else None)
    dims = 3 if spatial else 2
    for name, poses in kinematics.vehicles.items():
        ax.plot(*poses[:, :3, 3].T[:dims], lw=1.5, label=f"vehicle {name}")
    for k in range(len(geometry[0]["arms"])):
        ends = np.array([g["arms"][k][-1] for g in geometry])
        ax.plot(*ends.T[:dims], lw=1, ls="--", label=f"end effector {k + 1}")
    if geometry[0]["object"] is not None:
        ax.plot(*np.array([g["object"] for g in geometry]).T[:dims], lw=1, ls="-.", label="object / task frame")
    _draw_scene(ax, geometry[0], dims, 0.25)
    _draw_scene(ax, geometry[-1], dims, 0.9)
    _draw_obstacles(ax, run.scenario, dims)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if spatial:
        ax.set_zlabel("z [m]")
    else:
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    ax.set_title("paths (faint: scene at start, solid: at end)")
    ax.legend(fontsize=8, loc=LEGEND_LOCATION)
    _margins(figure, top=0.4)
    return _save(figure, path)


def _subsample(count: int, wanted: int) -> list[int]:
    """At most ``wanted`` evenly spread row indices of ``count`` rows, first and last included."""
    if count <= wanted:
        return list(range(count))
    return sorted(set(np.linspace(0, count - 1, wanted).round().astype(int).tolist()))


def _draw_scene(ax: Axes, geometry: dict[str, Any], dims: int, alpha: float, label: str | None = None,
                label_va: str = "bottom") -> list[Any]:
    """Draw one configuration (``label`` next to the first arm's tip); returns the artists (for animation)."""
    artists = []
    for hull in geometry["vehicles"]:
        artists += ax.plot(*hull.T[:dims], color="tab:blue", lw=1.5, alpha=alpha)
    for arm in geometry["arms"]:
        artists += ax.plot(*arm.T[:dims], "-o", color="tab:orange", lw=2, ms=3, alpha=alpha)
    if geometry["object"] is not None:
        artists += ax.plot(*geometry["object"][:dims, None], "s", color="tab:green", ms=6, alpha=alpha)
        for grasp in geometry["grasps"]:
            segment = np.array([geometry["object"], grasp])
            artists += ax.plot(*segment.T[:dims], color="tab:green", lw=1.5, alpha=alpha)
    if label:
        anchor = geometry["arms"][0][-1] if geometry["arms"] else np.zeros(3)
        artists.append(ax.text(*anchor[:dims], f"  {label}", fontsize=8, va=label_va))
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


def plot_scene(run: Run, path: Path, count: int = SCENE_SNAPSHOTS) -> Path | None:
    """The scene at ``count`` instants composed in one picture (later instants darker)."""
    if run.scenario is None or run.joints is None:
        return None
    rows = _subsample(run.joints.stamps.size, count)
    geometry = [scene_geometry(run.scenario, q) for q in scene_positions(run, rows)]
    figure, ax, dims = _scene_figure(run, geometry, 9.0, title_room=0.9)
    last = len(rows) - 1
    for k, (row, g) in enumerate(zip(rows, geometry)):
        label = f"t = {run.joints.stamps[row]:.1f} s" if k in (0, last) else None
        _draw_scene(ax, g, dims, 0.2 + 0.8 * k / max(1, last), label, "bottom" if k == 0 else "top")
    instants = ", ".join(f"{run.joints.stamps[row]:.1f}" for row in rows)
    ax.set_title(f"scene at t = {instants} s (later: darker)\nvehicles blue, arms orange, object and grasps green",
                 fontsize=10)
    _margins(figure, top=0.75)
    return _save(figure, path)


def animate(run: Run, path: Path, frames: int = ANIMATION_FRAMES) -> Path | None:
    """A GIF of the whole run: ``frames`` subsampled instants at ANIMATION_FPS.

    The axes are drawn once; each frame blits the scene onto that background (Pillow writes the GIF).
    """
    if run.scenario is None or run.joints is None:
        return None
    rows = _subsample(run.joints.stamps.size, frames)
    geometry = [scene_geometry(run.scenario, q) for q in scene_positions(run, rows)]
    figure, ax, dims = _scene_figure(run, geometry, 6.0, title_room=0.4, dpi=ANIMATION_DPI)
    _margins(figure, top=0.3, bottom=0.5, left=0.7)
    clock = ax.text2D(0.02, 0.95, "", transform=ax.transAxes) if dims == 3 else \
        ax.text(0.02, 0.95, "", transform=ax.transAxes)
    canvas = figure.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(figure.bbox)
    images: list[Image.Image] = []
    palette: Image.Image | None = None   # the first frame's colours, shared by every frame
    for row, g in zip(rows, geometry):
        canvas.restore_region(background)
        artists = _draw_scene(ax, g, dims, 1.0)
        clock.set_text(f"sim time {run.joints.stamps[row]:.2f} s")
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


def kpis_json(run: Run, kpis: Sequence[Kpi]) -> dict[str, Any]:
    """The JSON document of a run's KPIs."""
    return {
        "bag": str(run.bag),
        "complete": run.complete,
        "scenario": run.scenario.scenario.file if run.scenario is not None else None,
        "topics": run.topic_counts,
        "not_recorded": [t for t in SUITE_TOPICS if not run.recorded(t)],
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
    kpis = compute_kpis(run, kinematics)
    result = Review(out, kpis)
    result.kpi_json = out / "kpis.json"
    result.kpi_json.write_text(json.dumps(kpis_json(run, kpis), indent=2), encoding="utf-8")
    (out / "kpis.md").write_text(kpi_table(kpis) + "\n", encoding="utf-8")
    makers: list[tuple[str, Callable[[Path], Path | None], str]] = [
        ("task variables and errors", lambda p: plot_task(run, p), "task.png"),
        ("joint positions and velocities", lambda p: plot_joints(run, p), "joints.png"),
        ("paths", lambda p: plot_trajectories(run, kinematics, p), "trajectories.png"),
        ("scene at several instants", lambda p: plot_scene(run, p), "scene.png"),
        ("guidance status", lambda p: plot_guidance(run, p), "guidance.png"),
    ]
    if animation:
        makers.append(("animation of the run", lambda p: animate(run, p), "animation.gif"))
    with plt.rc_context(PLOT_STYLE):
        for caption, make, name in makers:
            written = make(out / name)
            if written is not None:
                result.images[caption] = written
    missing = [t for t in SUITE_TOPICS if not run.recorded(t)]
    summary = (f"<p>bag <code>{html.escape(str(run.bag))}</code> ({'complete' if run.complete else 'truncated'}), "
               f"scenario: {html.escape(run.scenario.scenario.file) if run.scenario else 'unknown (no scene pictures)'}"
               f"</p><p>not recorded: {html.escape(', '.join(missing) or 'nothing')}</p>")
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


def _plot_compare(runs: Sequence[tuple[str, Run]], path: Path) -> Path | None:
    """Task error norm and max |joint velocity| over sim time of both runs."""
    figure, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    drawn = False
    for label, run in runs:
        result = task_errors(run)
        if result is not None:
            axes[0].plot(result[0], _error_norm(result[2]), lw=0.9, label=label)
            drawn = True
        if run.joints is not None:
            speeds = np.nanmax(np.abs(run.joints.velocities), axis=1)
            axes[1].plot(run.joints.stamps, speeds, lw=0.9, label=label)
            drawn = True
        for switch in run.switches:
            axes[1].axvline(switch.time, ls=":", color="k", lw=0.8)
    if not drawn:
        plt.close(figure)
        return None
    axes[0].set_ylabel("task error norm [m|rad]")
    axes[1].set_ylabel("max |joint velocity| [m/s|rad/s]")
    axes[1].set_xlabel("sim time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title("A vs B (dotted: state switches)")
    _margins(figure, top=0.4)
    return _save(figure, path)


def compare(first: str | Path, second: str | Path, output: str | Path,
            scenario: str | Path | None = None) -> tuple[Path, dict[str, dict[str, Any]]]:
    """Compare two bags: ``compare.json`` (KPIs and B − A), ``compare.png`` and ``compare.html``."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    runs, kpis = [], []
    for label, path in (("A", first), ("B", second)):
        run = load_run(path, scenario)
        runs.append((f"{label}: {run_name(run.bag)}", run))
        kpis.append(compute_kpis(run, run_kinematics(run)))
    differences = kpi_differences(kpis[0], kpis[1])
    document = {"a": str(runs[0][1].bag), "b": str(runs[1][1].bag), "kpis": differences}
    (out / "compare.json").write_text(json.dumps(document, indent=2), encoding="utf-8")
    rows = "".join(f"<tr><td>{html.escape(name)}</td><td>{format_value(d['a'])}</td><td>{format_value(d['b'])}</td>"
                   f"<td>{format_value(d['b_minus_a'])}</td><td>{html.escape(d['unit'])}</td></tr>"
                   for name, d in differences.items())
    table = f"<table><tr><th>KPI</th><th>A</th><th>B</th><th>B − A</th><th>unit</th></tr>{rows}</table>"
    with plt.rc_context(PLOT_STYLE):
        plot = _plot_compare(runs, out / "compare.png")
    sections = [("Runs", f"<p>A: <code>{html.escape(document['a'])}</code><br>B: <code>{html.escape(document['b'])}</code></p>"),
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

