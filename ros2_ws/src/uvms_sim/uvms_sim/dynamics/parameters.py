"""Typed, validated parameters of the dynamic plant (vehicle, thrusters, arms, control, environment).

A parameter set is a mapping with the sections of ``uvms_sim/plants/bluerov2_heavy.yaml``
(the defaults, every value with its source there). :func:`plant_parameters` deep-merges a
partial mapping (a scenario's ``plant.parameters``, or a YAML file) over the defaults and
validates the result (:func:`scenario_plant_parameters` for a scenario's ``plant`` section);
a bad value raises :class:`PlantParameterError` naming its key path
(``plant.vehicle.mass: must be positive ...``). Nothing is evaluated: values must be YAML numbers
or lists of them.

Units are SI throughout: m, kg, s, N, N m, rad. Vectors of the vehicle are in the body frame
named by ``vehicle.body_frame``: ``frd`` (forward, starboard, down, as published) is converted
to the scene's body frame ``flu`` (forward, port, up; the scene's world z axis points up) by
negating the y and z components of every position and direction; the diagonal inertia, added
mass and damping are unchanged by that reflection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from uvms_core.errors import UvmsError
from uvms_core.scenario import Scenario, ScenarioError, format_key_path
from uvms_core.scenario.files import FileLimitError, read_bounded
from uvms_core.scenario.limits import MAX_SCENARIO_BYTES
from uvms_core.scenario.yaml_lines import load_bounded

DEFAULT_PLANT = "bluerov2_heavy.yaml"
"""The default parameter set: ``plants/`` of the uvms_sim package, installed in ``share/uvms_sim/plants``."""

FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])
"""Reflection between the published FRD body frame and the scene's FLU body frame."""

KeyPath = tuple[str | int, ...]


class PlantParameterError(UvmsError, ValueError):
    """A plant parameter is missing, unknown or out of range; ``key_path`` says which."""

    def __init__(self, key_path: KeyPath, reason: str) -> None:
        self.key_path = key_path
        self.reason = reason
        super().__init__(f"{format_key_path(key_path)}: {reason}")


@dataclass(frozen=True)
class CurrentParameters:
    """Irrotational water current: world-frame velocity (m/s), reached linearly over ``ramp_time`` (s)."""

    velocity: np.ndarray
    ramp_time: float

    def at(self, t: float) -> np.ndarray:
        """Current velocity (m/s, world frame) at time ``t`` (s)."""
        if self.ramp_time == 0.0:
            return self.velocity
        return self.velocity * min(max(t / self.ramp_time, 0.0), 1.0)


@dataclass(frozen=True)
class EnvironmentParameters:
    """Gravity g (m/s²), water density ρ (kg/m³) and the current."""

    gravity: float
    water_density: float
    current: CurrentParameters


@dataclass(frozen=True)
class VehicleParameters:
    """Rigid body and Fossen hydrodynamic coefficients of the vehicle (scene FLU body frame).

    ``added_mass``, ``linear_damping``, ``quadratic_damping``: the diagonals of M_A, D_l and
    D_q over [surge, sway, heave, roll, pitch, yaw], positive numbers (−X_u̇ … −N_r|r|).
    """

    mass: float                    # kg
    volume: float                  # m³
    inertia: np.ndarray            # (3,) kg m² about the centre of gravity, body axes
    centre_of_gravity: np.ndarray  # (3,) m
    centre_of_buoyancy: np.ndarray  # (3,) m
    added_mass: np.ndarray         # (6,)
    linear_damping: np.ndarray     # (6,)
    quadratic_damping: np.ndarray  # (6,)


@dataclass(frozen=True)
class ThrusterFailure:
    """Thruster ``thruster`` (index from 0) produces no thrust from time ``at`` (s) on."""

    thruster: int
    at: float


@dataclass(frozen=True)
class ThrusterParameters:
    """Thruster layout (scene FLU body frame), saturation and first-order lag."""

    positions: np.ndarray   # (n, 3) m
    directions: np.ndarray  # (n, 3) unit vectors
    max_thrust: float       # N, |f_i| ≤ max_thrust
    time_constant: float    # s, τ ḟ + f = f_cmd (0: no lag)
    failures: tuple[ThrusterFailure, ...]


@dataclass(frozen=True)
class ArmParameters:
    """Arm model choices: planar link mass (kg), viscous joint damping, planar torque limit."""

    planar_link_mass: float
    joint_damping: float        # N m s/rad or N s/m
    planar_torque_limit: float  # N m or N


@dataclass(frozen=True)
class ControlParameters:
    """Low-level PID bandwidths (rad/s) and the integral-term bound (m/s² or rad/s²)."""

    vehicle_bandwidth: float
    joint_bandwidth: float
    integral_limit: float


@dataclass(frozen=True)
class PlantParameters:
    """Everything the dynamic plant needs besides the scenario."""

    internal_step: float  # s
    environment: EnvironmentParameters
    vehicle: VehicleParameters
    thrusters: ThrusterParameters
    arms: ArmParameters
    control: ControlParameters

    @property
    def weight(self) -> float:
        """W = m g of the vehicle (N)."""
        return self.vehicle.mass * self.environment.gravity

    @property
    def buoyancy(self) -> float:
        """B = ρ g ∇ of the vehicle (N)."""
        return self.environment.water_density * self.environment.gravity * self.vehicle.volume


# --------------------------------------------------------------------------- validation helpers


class _Section:
    """One mapping of the parameter tree: typed reads by key, then a check for unknown keys."""

    def __init__(self, data: Any, path: KeyPath) -> None:
        if not isinstance(data, Mapping):
            raise PlantParameterError(path, f"must be a mapping, got {type(data).__name__}")
        self.data, self.path, self.read = data, path, set()

    def _get(self, key: str) -> Any:
        if key not in self.data:
            raise PlantParameterError((*self.path, key), "is missing")
        self.read.add(key)
        return self.data[key]

    def section(self, key: str) -> "_Section":
        return _Section(self._get(key), (*self.path, key))

    def number(self, key: str, minimum: float = 0.0, strict: bool = False) -> float:
        """A finite number ≥ ``minimum`` (> when ``strict``)."""
        return _number(self._get(key), (*self.path, key), minimum, strict)

    def vector(self, key: str, length: int | None, minimum: float = -math.inf) -> np.ndarray:
        return _vector(self._get(key), (*self.path, key), length, minimum)

    def matrix(self, key: str, columns: int) -> np.ndarray:
        value = self._get(key)
        path = (*self.path, key)
        if not isinstance(value, list) or not value:
            raise PlantParameterError(path, "must be a non-empty list of rows")
        return np.array([_vector(row, (*path, i), columns) for i, row in enumerate(value)])

    def text(self, key: str, choices: tuple[str, ...]) -> str:
        value = self._get(key)
        if value not in choices:
            raise PlantParameterError((*self.path, key), f"must be one of {list(choices)}, got {value!r}")
        return value

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.read, key=str)
        if unknown:
            raise PlantParameterError((*self.path, unknown[0]), f"is not a parameter here (known: {sorted(self.read)})")


def _number(value: Any, path: KeyPath, minimum: float = -math.inf, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PlantParameterError(path, f"must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise PlantParameterError(path, f"must be finite, got {value}")
    if value < minimum or (strict and value == minimum):
        bound = "positive" if (strict and minimum == 0.0) else f"{'>' if strict else '>='} {minimum:g}"
        raise PlantParameterError(path, f"must be {bound}, got {value:g}")
    return value


def _vector(value: Any, path: KeyPath, length: int | None, minimum: float = -math.inf) -> np.ndarray:
    if not isinstance(value, list) or (length is not None and len(value) != length):
        raise PlantParameterError(path, f"must be a list of {length} numbers, got {value!r}")
    return np.array([_number(v, (*path, i), minimum) for i, v in enumerate(value)])


def _merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """``override`` deep-merged over ``base`` (mappings merge, anything else replaces)."""
    out = dict(base)
    for key, value in override.items():
        mergeable = isinstance(value, Mapping) and isinstance(out.get(key), Mapping)
        out[key] = _merge(out[key], value) if mergeable else value
    return out


# --------------------------------------------------------------------------- sections


def _environment(s: _Section) -> EnvironmentParameters:
    current = s.section("current")
    result = EnvironmentParameters(s.number("gravity", strict=True), s.number("water_density", strict=True),
                                   CurrentParameters(current.vector("velocity", 3), current.number("ramp_time")))
    current.done()
    s.done()
    return result


def _vehicle(s: _Section) -> VehicleParameters:
    frame = FRD_TO_FLU if s.text("body_frame", ("frd", "flu")) == "frd" else np.eye(3)
    result = VehicleParameters(
        mass=s.number("mass", strict=True),
        volume=s.number("volume"),
        inertia=s.vector("inertia", 3, 0.0),
        centre_of_gravity=frame @ s.vector("centre_of_gravity", 3),
        centre_of_buoyancy=frame @ s.vector("centre_of_buoyancy", 3),
        added_mass=s.vector("added_mass", 6, 0.0),
        linear_damping=s.vector("linear_damping", 6, 0.0),
        quadratic_damping=s.vector("quadratic_damping", 6, 0.0),
    )
    if np.any(result.inertia <= 0.0):
        raise PlantParameterError((*s.path, "inertia"),
                                  f"moments of inertia must be positive, got {result.inertia.tolist()}")
    s.done()
    return result


def _thrusters(s: _Section, frame: np.ndarray) -> ThrusterParameters:
    positions = s.matrix("positions", 3)
    directions = s.matrix("directions", 3)
    path = (*s.path, "directions")
    if len(directions) != len(positions):
        raise PlantParameterError(path, f"has {len(directions)} rows for {len(positions)} positions")
    norms = np.linalg.norm(directions, axis=1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > 1e-6)
    if bad.size:
        raise PlantParameterError((*path, int(bad[0])), f"must be a unit vector, its norm is {norms[bad[0]]:.6g}")
    failures = []
    raw = s._get("failures")
    if not isinstance(raw, list):
        raise PlantParameterError((*s.path, "failures"), "must be a list of {thruster, at}")
    for i, item in enumerate(raw):
        f = _Section(item, (*s.path, "failures", i))
        index = f._get("thruster")
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(positions):
            raise PlantParameterError((*f.path, "thruster"),
                                      f"must be a thruster index 0..{len(positions) - 1}, got {index!r}")
        failures.append(ThrusterFailure(index, f.number("at")))
        f.done()
    result = ThrusterParameters(positions @ frame.T, directions @ frame.T, s.number("max_thrust", strict=True),
                                s.number("time_constant"), tuple(failures))
    s.done()
    return result


def _arms(s: _Section) -> ArmParameters:
    result = ArmParameters(s.number("planar_link_mass", strict=True), s.number("joint_damping"),
                           s.number("planar_torque_limit", strict=True))
    s.done()
    return result


def _control(s: _Section) -> ControlParameters:
    result = ControlParameters(s.number("vehicle_bandwidth", strict=True), s.number("joint_bandwidth", strict=True),
                               s.number("integral_limit"))
    s.done()
    return result


def default_plant_file() -> Path:
    """The default parameter file: the source tree's (``plants/`` beside the ``uvms_sim`` Python
    package), else the installed package share's."""
    source = Path(__file__).resolve().parents[2] / "plants" / DEFAULT_PLANT
    if source.is_file():
        return source
    try:
        return Path(get_package_share_directory("uvms_sim")) / "plants" / DEFAULT_PLANT
    except (PackageNotFoundError, OSError):  # OSError: no ament prefix path at all
        raise PlantParameterError(("plant",), f"default parameter file {DEFAULT_PLANT} not found at {source} "
                                  "nor in the uvms_sim package share") from None


def read_plant_file(path: str | Path) -> dict[str, Any]:
    """The mapping of a plant parameter file (YAML, safe loader: plain data only), read within the
    limits of a scenario file (a regular file, size and YAML nodes bounded: ``docs/limits.md``)."""
    try:
        data, _ = load_bounded(read_bounded(Path(path), MAX_SCENARIO_BYTES, "MAX_SCENARIO_BYTES"))
    except (FileLimitError, yaml.YAMLError) as error:
        raise PlantParameterError(("plant",), f"cannot read {path}: {error}") from None
    if not isinstance(data, Mapping):
        raise PlantParameterError(("plant",), f"{path} must hold a mapping, got {type(data).__name__}")
    return dict(data)


def plant_parameters(overrides: Mapping[str, Any] | None = None,
                     defaults: str | Path | None = None) -> PlantParameters:
    """Validated parameters: ``overrides`` (e.g. a scenario's ``plant:`` section) over the file
    ``defaults`` (default: :func:`default_plant_file`).

    Raises :class:`PlantParameterError` naming the key path (``plant.<section>.<key>``) of the
    first bad, missing or unknown value.
    """
    data = _merge(read_plant_file(defaults or default_plant_file()), overrides or {})
    root = _Section(data, ("plant",))
    step = root.number("internal_step", strict=True)
    vehicle_section = root.section("vehicle")
    frame = FRD_TO_FLU if vehicle_section.data.get("body_frame") == "frd" else np.eye(3)
    result = PlantParameters(step, _environment(root.section("environment")), _vehicle(vehicle_section),
                             _thrusters(root.section("thrusters"), frame), _arms(root.section("arms")),
                             _control(root.section("control")))
    root.done()
    return result


def scenario_plant_parameters(scenario: Scenario, extra: Mapping[str, Any] | None = None) -> PlantParameters:
    """The dynamic plant's parameters of ``scenario``: ``extra`` (e.g. a command line's) over its
    ``plant.parameters`` over ``plant.file`` (relative to the scenario file; default
    :func:`default_plant_file`).

    A bad value raises :class:`~uvms_core.scenario.ScenarioError` naming the scenario file,
    the key under ``plant.parameters`` (or ``plant.file``) and the parameter file merged under it.
    """
    plant = scenario.spec.plant
    defaults = None
    if plant.file is not None:
        defaults = (Path(plant.file) if Path(plant.file).is_absolute()
                    else Path(scenario.file).resolve().parent / plant.file)
    try:
        return plant_parameters(_merge(plant.parameters, extra or {}), defaults)
    except PlantParameterError as error:
        if error.key_path == ("plant",):  # the parameter file itself
            raise ScenarioError(scenario.file, ("plant", "file"), error.reason) from None
        raise ScenarioError(scenario.file, ("plant", "parameters", *error.key_path[1:]),
                            f"{error.reason} (parameters merged over {defaults or default_plant_file()})") from None
