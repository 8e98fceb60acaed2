"""Hybrid operating-state model of the mission (thesis §4.3, §6.3 ``Mission.verifyState``, §7.1.2–§7.3.2).

The thesis changes the kinematic model while the task runs: near the arm
singularity q_m2 = 0 the vehicle becomes secondary and q_m2 primary with a
polynomial ramp (§7.1.2: to 0.78 rad in 1 s; §7.3.2: in 3 s); a locked joint
becomes primary at its lock value (§7.1.3); an obstacle adds a virtual chain
(§4.1.4, reconfiguration). It wrote one ``Mission`` subclass per simulation;
here one pure-Python machine reads everything from the scenario file.

Conditions
    Every reason for a system to leave its ``initial_state`` is a *condition*:

    * ``fault`` -- a joint lock, scheduled by the scenario (``faults[].at``) or
      reported from the plant (:meth:`OperatingStateMachine.report_fault`).
      Permanent: a locked joint stays locked for the rest of the run.
    * ``obstacle`` -- the distance from a link to an obstacle (signal
      ``distance:<obstacle>``) below ``safe_distance``; cleared above
      ``clear_distance``.
    * ``event`` -- a guard on a signal (a variable position, m or rad, or a
      measure ``<measure>:<of>``: arm manipulability, smallest singular value,
      joint-limit margin), entered below (above) ``enter`` and left above
      (below) ``leave``.

    * ``operator`` -- a request to keep a system in one of its states
      (:meth:`OperatingStateMachine.request_state`), until released.

    Each guard has hysteresis: between the two thresholds the guard keeps its
    value, so a signal oscillating inside the band cannot make it chatter
    (:class:`Hysteresis`).

Composition and precedence
    Several conditions may hold at once on one system. The *state* of the
    system is the state of its dominant condition, by precedence
    ``fault > obstacle > event > operator`` (ties: the earlier one, then declaration
    order); with none it is ``initial_state``. The partition is composed so
    that no condition undoes another:

    * primary = scenario ``primary`` ∪ primary variables of every system's
      state ∪ every variable *held* by an active condition (a locked joint, an
      event's ramped variable); a held variable is never made secondary by a
      weaker condition;
    * a variable held by two conditions takes the generator of the stronger
      one (a locked joint cannot follow a singularity ramp);
    * weights are those of the states, restricted to secondary variables.

Output
    :meth:`OperatingStateMachine.update` is called once per tick boundary
    with the current signals and returns a :class:`ModelUpdate`: the state of
    every system with its reason, the partition (primary list in scenario
    column order and weights), which variables changed role, the generators
    the changed variables need, the chain changes to apply (reconfiguration)
    and a revision counter incremented at every change of the model.

Reconfiguration
    :meth:`OperatingStateMachine.add_chain` / :meth:`~OperatingStateMachine.remove_chain`
    queue a :class:`ChainChange` (e.g. the virtual obstacle chain o between a
    point and the link that may collide, §4.1.4, Eqs. 4.13–4.15; or the
    circuit of a UVMS joining, Eqs. 4.22–4.23). It is reported at the next tick
    boundary with a new revision; its primary variables join the partition.

Nothing here touches ROS or the kinematics; the caller applies the update
(:mod:`uvms_mission.mission_run` for library runs, the mission node over DDS).

Modules: :mod:`~uvms_mission.operating_states.guards` (precedence, hysteresis,
the scenario's guards), :mod:`~uvms_mission.operating_states.model` (conditions,
system states, chain changes, :class:`ModelUpdate`) and
:mod:`~uvms_mission.operating_states.machine` (:class:`OperatingStateMachine`).
"""

from uvms_mission.operating_states.guards import (
    Hysteresis,
    OperatingStateError,
    Precedence,
    count_switches,
)
from uvms_mission.operating_states.machine import PLAN_CHECK_STEP, OperatingStateMachine
from uvms_mission.operating_states.model import ChainChange, Condition, ModelUpdate, SystemState

__all__ = [
    "PLAN_CHECK_STEP",
    "ChainChange",
    "Condition",
    "Hysteresis",
    "ModelUpdate",
    "OperatingStateError",
    "OperatingStateMachine",
    "Precedence",
    "SystemState",
    "count_switches",
]
