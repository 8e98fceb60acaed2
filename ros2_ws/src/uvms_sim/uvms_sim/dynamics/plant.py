"""Dynamic plant: the vehicle and arm joints move under thrust, joint torque and water loads.

Same interface as :class:`uvms_sim.kinematic_plant.KinematicPlant` (``names``, ``positions``,
``velocities``, ``locked``, ``lock``, ``apply_reference``), so the sim node can swap it in.
:meth:`DynamicPlant.apply_reference` receives q_r(t_{k+1}) once per guidance step Δt and
integrates the physics over Δt in ``internal_step`` substeps h (default 1 ms):

1. reference: the segment from the previous reference q_r(t_k) to q_r(t_{k+1}) on the
   configuration manifold, q_ref(t_k + s) = q_r(t_k) ⊕ (s/Δt)(q_r(t_{k+1}) ⊖ q_r(t_k)), and
   its rate v_ref = (q_r(t_{k+1}) ⊖ q_r(t_k))/Δt, the finite-difference feed-forward;
2. per substep: :class:`~.control.LowLevelController` → vehicle wrench → allocation, clip and
   thrust lag (:class:`~.thrusters.ThrusterBank`) → joint torques clipped to their limits;
3. forward dynamics with Pinocchio (CRBA for M_RB, RNEA for C_RB v) plus Fossen's loads
   (:mod:`.hydrodynamics`):

       (M_RB(q) + M_A) v̇ = τ_thr + τ_joint + τ_hyd(ν, v_c) − g(η) − D_j q̇ − C_RB(q, v) v,

   M_A and the vehicle loads acting on each vehicle's body-frame block of v; D_j the viscous
   joint damping. A locked joint is a constraint: its v and v̇ are 0 and the other DOFs are
   solved with the rows and columns of the free DOFs;
4. semi-implicit (symplectic) Euler: v ← v + h v̇, q ← q ⊕ h v (``pin.integrate``).

Thruster saturation (which, how long) is kept per thruster (:meth:`saturation_times`), joint
torque clipping in :attr:`torque_limited`.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

from uvms_core.scene_builder import BuiltScene
from uvms_sim.dynamics.control import LowLevelController
from uvms_sim.dynamics.hydrodynamics import PLANAR_DOFS, hydrodynamic_wrench, restoring_potential, restoring_wrench
from uvms_sim.dynamics.parameters import PlantParameters, plant_parameters
from uvms_sim.dynamics.rigid_body import UvmsModel, build_uvms_model
from uvms_sim.dynamics.thrusters import ThrusterBank
from uvms_sim.kinematic_plant import PlantInputError, ReferenceReport

SPATIAL_DOFS = np.arange(6)


class DynamicPlant:
    """Vehicle(s) and arm(s) of a built scenario under rigid-body dynamics, hydrodynamics and thrust.

    Args:
        built: the scenario's built scene (initial positions, chains, mounts).
        parameters: plant parameters (default: :func:`~.parameters.plant_parameters`, the BlueROV2 Heavy set).
    """

    def __init__(self, built: BuiltScene, parameters: PlantParameters | None = None) -> None:
        self.params = parameters or plant_parameters()
        scenario = built.scenario
        self.uvms: UvmsModel = build_uvms_model(built, self.params)
        self._names = scenario.hardware_variables()
        self._ignored = frozenset(v for chain in scenario.chains if chain.virtual for v in chain.spec.variables)
        initial = built.positions()
        self._positions = {v: float(initial[v]) for v in self._names}
        self._rates = {v: 0.0 for v in self._names}
        self._reference = dict(self._positions)
        self._q = self.uvms.configuration(self._positions)
        self._v = np.zeros(self.uvms.model.nv)
        self._free = np.ones(self.uvms.model.nv, dtype=bool)
        self._locked: set[str] = set()
        self._v_index = {name: i for block in self.uvms.arms for name, i in zip(block.variables, block.v_index)}
        self.banks = [ThrusterBank(self.params.thrusters, PLANAR_DOFS if b.planar else SPATIAL_DOFS)
                      for b in self.uvms.vehicles]
        self.controller = LowLevelController(self.uvms, self.params)
        self.time = 0.0
        self.torque_limited: list[str] = []  # joints whose torque the limit clipped during the last step
        self._joint_damping = np.zeros(self.uvms.model.nv)
        self._effort = np.full(self.uvms.model.nv, np.inf)
        for block in self.uvms.arms:
            self._joint_damping[block.v_index] = self.params.arms.joint_damping
            self._effort[block.v_index] = block.effort
        self._added_mass = np.zeros((self.uvms.model.nv, self.uvms.model.nv))
        for block, bank in zip(self.uvms.vehicles, self.banks):
            index = np.arange(block.v.start, block.v.stop)
            self._added_mass[index, index] = self.params.vehicle.added_mass[bank.dofs]

    # ------------------------------------------------------------------ KinematicPlant interface

    @property
    def names(self) -> list[str]:
        """Hardware variable names (scenario order)."""
        return list(self._names)

    @property
    def positions(self) -> list[float]:
        """Current positions (m, rad) in ``names`` order; vehicle angles are the chain's Euler angles."""
        return [self._positions[n] for n in self._names]

    @property
    def velocities(self) -> list[float]:
        """Current rates (m/s, rad/s) in ``names`` order: η̇ of the vehicle variables, q̇ of the joints."""
        return [self._rates[n] for n in self._names]

    @property
    def locked(self) -> list[str]:
        """Locked joints, in plant order."""
        return [n for n in self._names if n in self._locked]

    def lock(self, name: str) -> None:
        """Brake joint ``name`` where it is from now on (a joint-lock fault)."""
        if name not in self._positions:
            raise PlantInputError(f"cannot lock {name!r}: the plant has no such joint")
        if name not in self._v_index:
            raise PlantInputError(f"cannot lock {name!r}: vehicle variables have no brake")
        self._locked.add(name)
        i = self._v_index[name]
        self._free[i] = False
        self._v[i] = 0.0
        self._rates[name] = 0.0

    def apply_reference(self, names: Sequence[str], positions: Sequence[float], step: float) -> ReferenceReport:
        """Track the reference positions q_r(t + step) over one guidance step of ``step`` s.

        Unknown names are reported, virtual-chain names ignored, locked joints' references
        reported and ignored, variables without a reference hold their last one. The whole
        message is rejected, leaving the plant unchanged, if its lengths differ or a value is
        not finite.
        """
        if step <= 0.0 or not math.isfinite(step):
            raise PlantInputError(f"step must be a positive finite time in s, got {step}")
        if len(names) != len(positions):
            raise PlantInputError(f"reference has {len(names)} names but {len(positions)} positions")
        non_finite = [n for n, q in zip(names, positions) if not math.isfinite(q)]
        if non_finite:
            raise PlantInputError(f"reference positions are not finite for {non_finite}")
        report = ReferenceReport()
        target = dict(self._reference)
        for name, value in zip(names, positions):
            if name not in self._positions:
                if name not in self._ignored:
                    report.unknown.append(name)
            elif name in self._locked:
                report.locked.append(name)
            else:
                target[name] = float(value)
                report.applied.append(name)
        start = self.uvms.configuration(self._reference)
        delta = pin.difference(self.uvms.model, start, self.uvms.configuration(target))
        self._advance(step, start, delta, control=True)
        self._reference = target
        return report

    # ------------------------------------------------------------------ beyond the interface

    def coast(self, duration: float) -> None:
        """Integrate ``duration`` s with the controller off: thrust commands 0, joints free (no torque)."""
        self._advance(duration, self._q, np.zeros(self.uvms.model.nv), control=False)

    def set_state(self, positions: Mapping[str, float] | None = None,
                  velocities: Mapping[str, float] | None = None) -> None:
        """Place the plant at scenario positions / rates (m, rad, m/s, rad/s); the reference follows."""
        unknown = sorted((set(positions or {}) | set(velocities or {})) - set(self._positions))
        if unknown:
            raise PlantInputError(f"set_state names variables the plant does not have: {unknown}")
        self._positions.update({k: float(v) for k, v in (positions or {}).items()})
        self._rates.update({k: float(v) for k, v in (velocities or {}).items()})
        self._reference = dict(self._positions)
        self._q = self.uvms.configuration(self._positions)
        self._v = self.uvms.velocity(self._q, self._rates) * self._free

    def energy(self) -> float:
        """Mechanical energy (J): ½ vᵀ (M_RB + M_A) v + Σ (W z_g − B z_b) over the spatial vehicles."""
        mass = self._mass_matrix(self._q)
        potential = sum(restoring_potential(self.params, *self.uvms.vehicle_pose(self._q, block))
                        for block in self.uvms.vehicles if not block.planar)
        return float(0.5 * self._v @ mass @ self._v + potential)

    def thrusts(self) -> list[np.ndarray]:
        """Thrust of every thruster (N), one array per vehicle."""
        return [bank.thrust.copy() for bank in self.banks]

    @property
    def failed_thrusters(self) -> list[str]:
        """Thrusters failed so far (scheduled ``thrusters.failures``), as ``<vehicle chain>.<index>``."""
        return [f"{block.chain}.{i}" for block, bank in zip(self.uvms.vehicles, self.banks)
                for i in map(int, np.flatnonzero(bank.failed))]

    def saturation_times(self) -> dict[str, float]:
        """Seconds each thruster's command was clipped, keyed ``<vehicle chain>.<thruster index>``
        (thrusters never saturated are left out)."""
        return {f"{block.chain}.{i}": float(t) for block, bank in zip(self.uvms.vehicles, self.banks)
                for i, t in enumerate(bank.saturation_time) if t > 0.0}

    # ------------------------------------------------------------------ physics

    def _mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M_RB(q) + M_A (CRBA fills the upper triangle)."""
        upper = pin.crba(self.uvms.model, self.uvms.data, q)
        return np.triu(upper) + np.triu(upper, 1).T + self._added_mass

    def _passive(self, q: np.ndarray, v: np.ndarray, current_world: np.ndarray) -> np.ndarray:
        """τ_hyd − g(η) − D_j q̇ as a generalised force (per DOF of v)."""
        force = -self._joint_damping * v
        for block, bank in zip(self.uvms.vehicles, self.banks):
            rotation, _ = self.uvms.vehicle_pose(q, block)
            nu = np.zeros(6)
            nu[bank.dofs] = v[block.v]
            current = rotation.T @ current_world
            if block.planar:
                current[2] = 0.0
                wrench = hydrodynamic_wrench(self.params, nu, current)
            else:
                wrench = hydrodynamic_wrench(self.params, nu, current) + restoring_wrench(self.params, rotation)
            force[block.v] += wrench[bank.dofs]
        return force

    def _advance(self, duration: float, start: np.ndarray, delta: np.ndarray, control: bool) -> None:
        """Integrate ``duration`` s tracking start ⊕ s·delta (s ∈ [0, 1)) when ``control``."""
        model, data = self.uvms.model, self.uvms.data
        substeps = max(1, round(duration / self.params.internal_step))
        h = duration / substeps
        v_ref = delta / duration
        no_current = np.zeros(3)
        limited: set[str] = set()
        q, v = self._q, self._v
        for i in range(substeps):
            for bank in self.banks:
                bank.apply_failures(self.time)
            mass = self._mass_matrix(q)
            bias = pin.nonLinearEffects(model, data, q, v)
            actuation = np.zeros(model.nv)
            if control:
                q_ref = pin.integrate(model, start, delta * (i / substeps))
                acceleration = self.controller.acceleration(q, v, q_ref, v_ref, h, self._free)
                command = self.controller.generalized_force(mass, bias, self._passive(q, v, no_current), acceleration)
                command[~self._free] = 0.0  # a locked joint's brake takes its load
                clipped = np.clip(command, -self._effort, self._effort)
                limited.update(n for n, i_v in self._v_index.items() if clipped[i_v] != command[i_v])
                actuation = clipped
            for block, bank in zip(self.uvms.vehicles, self.banks):
                bank.step(bank.allocate(actuation[block.v]), h)  # coasting: a zero wrench, zero commands
                actuation[block.v] = bank.wrench()[bank.dofs]
            rhs = actuation + self._passive(q, v, self.params.environment.current.at(self.time)) - bias
            free = self._free
            accel = np.zeros(model.nv)
            accel[free] = np.linalg.solve(mass[np.ix_(free, free)], rhs[free])
            v = v + h * accel
            q = pin.integrate(model, q, h * v)
            self.time += h
        self._q, self._v = q, v
        self._positions = self.uvms.positions(q, self._positions)
        self._rates = self.uvms.rates(q, v)
        self.torque_limited = [n for n in self._names if n in limited]
