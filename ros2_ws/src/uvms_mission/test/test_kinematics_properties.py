"""Property-based tests of the screw-theory kinematics (hypothesis): random chains, partitions and inputs.

Random planar scenes (a PPR vehicle, one or two serial arms of R and P joints
with random link lengths and mounts, a Cartesian task chain closing on each
arm's end effector) and random spatial scenes (a 6-DOF vehicle, a DH arm, a
spatial task chain), with random primary/secondary partitions and random
primary velocities:

- a valid partition always solves to finite velocities, keeps the imposed
  primaries, and an undamped solve satisfies ``N q̇ ≈ 0``;
- a CLIK step from any finite reference leaves finite positions, or raises a
  :class:`KinematicsError`, never a non-finite scene;
- guidance's tick (:class:`GuidanceCore`) never publishes a non-finite
  reference, whatever the measured joints (random values, NaN, inf, unknown
  names, wrong lengths);
- invalid inputs raise the documented typed errors of ``kinematics/errors.py``:
  too few secondaries (:class:`PartitionError`), unknown variables
  (:class:`UnknownVariableError`), NaN/inf (:class:`NonFiniteInputError`),
  a singular ``N_s`` with damping off (:class:`SingularPartitionError`).

Examples are derandomised (fixed by the test source), so a CI run is the same
every time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from guidance_setup import configured_guidance
from uvms_core import guidance_core
from uvms_core.guidance_core import GuidanceCore
from uvms_core.kinematics import (
    ClikIntegrator,
    DampingPolicy,
    DaviesSolver,
    KinematicsError,
    NonFiniteInputError,
    PartitionError,
    Scene,
    SingularPartitionError,
    UnknownVariableError,
    planar_cartesian,
    planar_serial,
    serial_from_dh,
    spatial_cartesian_rpy,
    translation,
    vehicle_6dof,
    vehicle_planar,
)
from uvms_core.scenario import resolve_scenario_file

EXAMPLES = 200
PROFILE = settings(max_examples=EXAMPLES, derandomize=True, deadline=None, database=None,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
SCENARIO_7_1_1 = str(resolve_scenario_file("package://uvms_core/scenarios/7.1.1.yaml"))

angles = st.floats(-math.pi, math.pi, allow_nan=False)
finite_rates = st.floats(-10.0, 10.0, allow_nan=False)
bad_numbers = st.sampled_from([math.nan, math.inf, -math.inf])


@dataclass
class RandomScene:
    """A drawn scene and the text that says how it was drawn (shown when a property fails)."""

    scene: Scene
    description: str


@st.composite
def planar_scenes(draw) -> RandomScene:
    """A planar UVMS: PPR vehicle, 1–2 arms of 2–5 R/P joints, a task chain closing on each arm."""
    scene = Scene("planar")
    scene.add_chain("v", vehicle_planar(), positions=[draw(st.floats(-5, 5)), draw(st.floats(-5, 5)), draw(angles)])
    arms = draw(st.integers(1, 2))
    parts = []
    for a in range(arms):
        n = draw(st.integers(2, 5))
        kinds = draw(st.text(alphabet="RP", min_size=n, max_size=n))
        lengths = draw(st.lists(st.floats(0.3, 3.0), min_size=n, max_size=n))
        q = [draw(angles) if k == "R" else draw(st.floats(0.0, 1.0)) for k in kinds]
        mount = translation(draw(st.floats(0.5, 3.0)), draw(st.floats(-1.0, 1.0)))
        scene.add_chain(f"m{a}", planar_serial(lengths, kinds=kinds), base="v", mount=mount, positions=q)
        scene.add_chain(f"t{a}", planar_cartesian(), end=f"m{a}")
        parts.append(f"m{a}: {kinds} {np.round(lengths, 3).tolist()} q={np.round(q, 3).tolist()}")
    scene.close_virtual_chains()
    return RandomScene(scene, "; ".join(parts))


@st.composite
def spatial_scenes(draw) -> RandomScene:
    """A spatial UVMS: 6-DOF vehicle, a DH arm of 6–7 joints, a spatial task chain closing on it."""
    scene = Scene("spatial")
    pose = [draw(st.floats(-3, 3)) for _ in range(3)] + [draw(angles), draw(st.floats(-1.2, 1.2)), draw(angles)]
    scene.add_chain("v", vehicle_6dof(), positions=pose)
    n = draw(st.integers(6, 7))
    rows = [(draw(st.floats(0.0, 1.0)), draw(st.sampled_from([0.0, math.pi / 2, -math.pi / 2])) + draw(
        st.floats(-0.2, 0.2)), draw(st.floats(0.0, 0.8)), 0.0) for _ in range(n)]
    q = [draw(angles) for _ in range(n)]
    scene.add_chain("m", serial_from_dh(rows), base="v", mount=translation(draw(st.floats(0.3, 1.5))), positions=q)
    scene.add_chain("t", spatial_cartesian_rpy(), end="m")
    scene.close_virtual_chains()
    return RandomScene(scene, f"DH {np.round(rows, 3).tolist()} q={np.round(q, 3).tolist()}")


any_scene = st.one_of(planar_scenes(), spatial_scenes())


def _rows(scene: Scene) -> int:
    return scene.order * scene.n_circuits


@st.composite
def scenes_with_valid_partitions(draw) -> tuple[RandomScene, list[str]]:
    """A scene and a primary set leaving at least λl secondary variables."""
    case = draw(any_scene)
    variables = case.scene.variables
    most = len(variables) - _rows(case.scene)
    # Half the partitions are square (exact inverse, Eq. 3.33), the others redundant (pseudo-inverse, Eq. 6.1).
    count = most if draw(st.booleans()) else draw(st.integers(0, most))
    primary = draw(st.permutations(variables))[:count]
    return case, list(primary)


def _finite(array) -> bool:
    return bool(np.all(np.isfinite(np.asarray(array, dtype=float))))


# --------------------------------------------------------------------------- valid inputs


@PROFILE
@given(scenes_with_valid_partitions(), st.data())
def test_a_valid_partition_solves_to_finite_rates_that_satisfy_the_constraint(case, data) -> None:
    (random_scene, primary) = case
    scene = random_scene.scene
    solver = DaviesSolver(scene, primary)
    part = solver.partition
    qdot_p = np.array(data.draw(st.lists(finite_rates, min_size=len(part.primary), max_size=len(part.primary))))
    result = solver.solve(qdot_p)
    assert _finite(result.qdot), random_scene.description
    np.testing.assert_array_equal(result.qdot[part.primary], qdot_p)
    n = scene.network_matrix()
    event(f"{'planar' if scene.order == 3 else 'spatial'} {result.method}")
    if result.damping == 0.0:
        # Undamped (σ_min of N_s ≥ the damping threshold): N q̇ = 0 up to round-off scaled by the conditioning.
        assert result.rank == result.rows
        scale = 1.0 + float(np.linalg.norm(n)) * float(np.linalg.norm(result.qdot))
        assert float(np.linalg.norm(n @ result.qdot)) <= 1e-9 * max(1.0, result.condition) * scale, \
            (random_scene.description, primary, result.condition)
        assert result.residual == pytest.approx(float(np.linalg.norm(n @ result.qdot)), abs=1e-9 * scale)
    else:
        assert result.method == "damped" and math.isfinite(result.residual)


@PROFILE
@given(scenes_with_valid_partitions(), st.data())
def test_a_clik_step_from_a_finite_reference_never_leaves_non_finite_positions(case, data) -> None:
    random_scene, primary = case
    scene = random_scene.scene
    solver = DaviesSolver(scene, primary)
    method = data.draw(st.sampled_from(["euler", "rk4"]))
    integrator = ClikIntegrator(solver, {}, method)
    count = len(solver.partition.primary)
    start = scene.positions[solver.partition.primary]
    offset = np.array(data.draw(st.lists(st.floats(-0.5, 0.5), min_size=count, max_size=count)))
    rate = np.array(data.draw(st.lists(finite_rates, min_size=count, max_size=count)))

    def reference(t: float) -> tuple[np.ndarray, np.ndarray]:
        return start + offset + rate * t, rate

    before = scene.positions
    try:
        step = integrator.step(0.0, 0.01, reference)
    except KinematicsError as error:
        event(f"refused: {type(error).__name__}")
        return  # a documented refusal (e.g. numerically singular beyond damping) is allowed
    assert _finite(scene.positions), (random_scene.description, primary, before.tolist())
    assert _finite(step.solve.qdot)


@lru_cache(maxsize=1)
def _guidance() -> tuple[GuidanceCore, list[str], list[str]]:
    """Guidance of §7.1.1 configured with the mission's first active chain (built once per session)."""
    core, plan = configured_guidance(SCENARIO_7_1_1)
    hardware = [v for c in plan.scenario.chains if not c.virtual for v in c.spec.variables]
    return core, hardware, list(core.config.primary)


@st.composite
def measured_joint_states(draw) -> tuple[list[str], list[float], str]:
    """Joint states guidance may receive: plausible, jumping far, NaN/inf, unknown names, wrong lengths."""
    _, hardware, _ = _guidance()
    kind = draw(st.sampled_from(["plausible", "far", "non-finite", "unknown name", "short", "long", "subset"]))
    values = [draw(st.floats(-math.pi, math.pi)) for _ in hardware]
    names = list(hardware)
    if kind == "far":
        values = [draw(st.floats(-1e6, 1e6)) for _ in hardware]
    elif kind == "non-finite":
        values[draw(st.integers(0, len(values) - 1))] = draw(bad_numbers)
    elif kind == "unknown name":
        names[draw(st.integers(0, len(names) - 1))] = draw(st.text(min_size=1, max_size=12).filter(
            lambda s: s not in hardware))
    elif kind == "short":
        values = values[:draw(st.integers(0, len(values) - 1))]
    elif kind == "long":
        values = values + [0.0] * draw(st.integers(1, 3))
    elif kind == "subset":
        keep = draw(st.integers(1, len(names)))
        names, values = names[:keep], values[:keep]
    return names, values, kind


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")  # numpy on the NaN samples drawn
@PROFILE
@given(measured_joint_states(), st.lists(st.floats(-5.0, 5.0), min_size=6, max_size=6), st.data())
def test_guidance_never_publishes_a_non_finite_reference(measured, task, data) -> None:
    core, hardware, primary = _guidance()
    names, values, kind = measured
    q_d = np.array(task[:len(primary)])
    qdot_d = np.array(data.draw(st.lists(finite_rates, min_size=len(primary), max_size=len(primary))))
    if data.draw(st.booleans()):  # sometimes a non-finite task sample as well
        q_d[data.draw(st.integers(0, len(primary) - 1))] = data.draw(bad_numbers)

    def reference(t: float) -> tuple[np.ndarray, np.ndarray]:
        return q_d + qdot_d * t, qdot_d

    outcome = core.step(0.0, 0.01, names, values, reference)
    event(f"{kind}: {'held' if outcome.held else 'solved'}")
    assert _finite(outcome.positions) and _finite(outcome.velocities), (kind, names, values, outcome.message)
    assert outcome.names == core.scenario_variables and len(outcome.positions) == len(outcome.names)
    if kind in ("non-finite", "unknown name", "short", "long") or not _finite(q_d):
        assert outcome.held and outcome.flags & guidance_core.FLAG_HOLD, (kind, outcome.message)
        assert outcome.velocities == [0.0] * len(outcome.names)


# --------------------------------------------------------------------------- invalid inputs


@PROFILE
@given(any_scene, st.data())
def test_too_few_secondary_variables_raise_partition_error(random_scene, data) -> None:
    scene = random_scene.scene
    variables = scene.variables
    count = data.draw(st.integers(len(variables) - _rows(scene) + 1, len(variables)))
    primary = data.draw(st.permutations(variables))[:count]
    with pytest.raises(PartitionError, match="secondary variables but λl"):
        DaviesSolver(scene, primary).partition


@PROFILE
@given(scenes_with_valid_partitions(), st.text(min_size=1, max_size=16), st.data())
def test_unknown_variables_raise_unknown_variable_error(case, name, data) -> None:
    random_scene, primary = case
    scene = random_scene.scene
    assume(name not in scene.variables and name not in scene.chain_names)
    position = data.draw(st.integers(0, len(primary)))
    with pytest.raises(UnknownVariableError) as caught:
        DaviesSolver(scene, primary[:position] + [name] + primary[position:]).partition
    assert caught.value.name == name
    with pytest.raises(UnknownVariableError):
        DaviesSolver(scene, primary, weights={name: 2.0})
    with pytest.raises(UnknownVariableError):
        scene.set_positions({name: 0.0})


@PROFILE
@given(scenes_with_valid_partitions(), bad_numbers, st.data())
def test_non_finite_inputs_raise_non_finite_input_error_and_leave_the_scene_unchanged(case, bad, data) -> None:
    random_scene, primary = case
    scene = random_scene.scene
    solver = DaviesSolver(scene, primary)
    count = len(solver.partition.primary)
    before = scene.positions
    target = data.draw(st.sampled_from(["velocities", "positions", "position map", "bias", "weights"]
                                       if count else ["positions", "position map", "bias", "weights"]))
    with pytest.raises(NonFiniteInputError):
        if target == "velocities":
            qdot_p = np.zeros(count)
            qdot_p[data.draw(st.integers(0, count - 1))] = bad
            solver.solve(qdot_p)
        elif target == "positions":
            q = scene.positions
            q[data.draw(st.integers(0, len(q) - 1))] = bad
            scene.set_positions(q)
        elif target == "position map":
            scene.set_positions({data.draw(st.sampled_from(scene.variables)): bad})
        elif target == "bias":
            bias = np.zeros(_rows(scene))
            bias[data.draw(st.integers(0, len(bias) - 1))] = bad
            solver.solve(np.zeros(count), bias)
        else:
            DaviesSolver(scene, primary, weights={data.draw(st.sampled_from(scene.variables)): bad})
    np.testing.assert_array_equal(scene.positions, before)


@PROFILE
@given(scenes_with_valid_partitions(), st.integers(0, 12))
def test_wrong_primary_velocity_count_raises_partition_error(case, count) -> None:
    random_scene, primary = case
    solver = DaviesSolver(random_scene.scene, primary)
    assume(count != len(solver.partition.primary))
    with pytest.raises(PartitionError, match="primary velocities"):
        solver.solve(np.zeros(count))


@PROFILE
@given(st.lists(st.floats(0.3, 3.0), min_size=3, max_size=3), angles, angles, angles,
       st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda v: max(map(abs, v)) > 1e-3))
def test_a_stretched_arm_is_singular_with_damping_off_and_damped_with_it_on(lengths, q1, q3, psi, task_rate) -> None:
    """RRR arm with q2 = 0: its three joint axes lie on one line, so the square N_s of a stationary
    vehicle (primaries: vehicle and task) has rank 2 < λl = 3."""
    scene = Scene("planar")
    scene.add_chain("v", vehicle_planar(), positions=[0.0, 0.0, psi])
    scene.add_chain("m", planar_serial(lengths), base="v", mount=translation(1.0), positions=[q1, 0.0, q3])
    scene.add_chain("t", planar_cartesian(), end="m")
    scene.close_virtual_chains()
    qdot_p = np.concatenate([np.zeros(3), task_rate])
    with pytest.raises(SingularPartitionError) as caught:
        DaviesSolver(scene, ["v", "t"], damping=DampingPolicy(enabled=False)).solve(qdot_p)
    assert caught.value.rank < caught.value.rows == 3
    damped = DaviesSolver(scene, ["v", "t"]).solve(qdot_p)
    assert damped.method == "damped" and damped.damping > 0.0 and _finite(damped.qdot)
