"""Typed exceptions for every bad input."""
from __future__ import annotations

import numpy as np
import pytest

from uvms_core.kinematics import (
    ChainDefinitionError,
    ChainRole,
    CircuitError,
    ClikIntegrator,
    DampingPolicy,
    DaviesSolver,
    DisconnectedGraphError,
    DuplicateNameError,
    FeedbackUnavailableError,
    Joint,
    KinematicsError,
    NonFiniteInputError,
    PartitionError,
    Scene,
    SingularPartitionError,
    SubChain,
    UnknownVariableError,
    VirtualChainError,
    planar_cartesian,
    spatial_cartesian_rpy,
    translation,
    vehicle_6dof,
    vehicle_planar,
)
from uvms_core.kinematics.scenarios import uvms_one_arm


def test_unknown_variable():
    s = uvms_one_arm().scene
    with pytest.raises(UnknownVariableError, match="m.q9"):
        DaviesSolver(s, ["v", "m.q9"]).partition
    with pytest.raises(UnknownVariableError):
        s.set_positions({"nope.x": 1.0})
    with pytest.raises(UnknownVariableError):
        s.add_chain("x", planar_cartesian(), base="ghost")
    with pytest.raises(UnknownVariableError):
        DaviesSolver(s, ["v", "t"], weights={"q_v1": 2.0})
    with pytest.raises(KeyError):  # also a KeyError for dict-like callers
        s.indices(["q_m1"])


def test_disconnected_graph():
    s = uvms_one_arm().scene
    with pytest.raises(DisconnectedGraphError, match="connected"):
        s.remove_chain("v")
    with pytest.raises(DisconnectedGraphError):
        Scene("planar").variables


def test_virtual_chain_changing_mobility_or_dependent():
    s = Scene("planar")
    s.add_chain("v", vehicle_planar())
    pp = SubChain((Joint.prismatic("x", (1, 0, 0)), Joint.prismatic("y", (0, 1, 0))), np.tile(np.eye(4), (2, 1, 1)),
                  ChainRole.TASK)
    with pytest.raises(VirtualChainError, match="mobility"):
        s.add_chain("t", pp, end="v")
    dependent = SubChain((Joint.prismatic("x", (1, 0, 0)), Joint.prismatic("x2", (1, 0, 0)),
                          Joint.revolute("psi", (0, 0, 1))), np.tile(np.eye(4), (3, 1, 1)), ChainRole.TASK)
    with pytest.raises(VirtualChainError, match="dependent"):
        s.add_chain("t", dependent, end="v")
    sp = Scene("spatial")
    sp.add_chain("v", vehicle_6dof())
    with pytest.raises(VirtualChainError):
        sp.add_chain("t", SubChain(spatial_cartesian_rpy().joints[:5], np.tile(np.eye(4), (5, 1, 1)), ChainRole.TASK),
                     end="v")


def test_partition_with_too_few_secondary_variables():
    s = uvms_one_arm().scene
    with pytest.raises(PartitionError, match="λl = 3"):
        DaviesSolver(s, ["v", "t", "m.q1"]).partition


def test_singular_ns_with_damping_disabled():
    s = uvms_one_arm(q_m=(0.3, 0.0, 0.2)).scene
    solver = DaviesSolver(s, ["v", "t"], damping=DampingPolicy(enabled=False))
    with pytest.raises(SingularPartitionError, match="rank 2 < λl = 3"):
        solver.solve(np.zeros(6) + 0.1)


def test_non_finite_inputs():
    sc = uvms_one_arm()
    s = sc.scene
    with pytest.raises(NonFiniteInputError):
        s.set_positions(np.full(9, np.nan))
    with pytest.raises(NonFiniteInputError):
        sc.solver().solve(np.array([0, 0, 0, np.inf, 0, 0]))
    with pytest.raises(NonFiniteInputError):
        s.add_chain("o", planar_cartesian(), mount=translation(np.nan, 0))
    assert np.all(np.isfinite(s.positions))  # failed inputs leave the state untouched


def test_circuits_definition_and_chain_errors():
    s = uvms_one_arm().scene
    with pytest.raises(CircuitError, match="closed"):
        s.set_circuits([[("v", 1), ("m", 1)]])
    with pytest.raises(DuplicateNameError):
        s.add_chain("v", vehicle_planar())
    with pytest.raises(ChainDefinitionError, match="planar"):
        s.add_chain("w", vehicle_6dof())
    with pytest.raises(ChainDefinitionError):
        Joint.revolute("bad", (0, 0, 0))
    with pytest.raises(ChainDefinitionError):
        s.set_positions(np.zeros(4))


def test_clik_feedback_unavailable():
    sc = uvms_one_arm()
    integ = ClikIntegrator(sc.solver(), {"v.x": 1.0})
    with pytest.raises(FeedbackUnavailableError):
        integ.actual()
    with pytest.raises(PartitionError):
        ClikIntegrator(sc.solver(), {"m.q1": 1.0}).actual()


def test_all_errors_share_a_base_class():
    for cls in (ChainDefinitionError, CircuitError, DisconnectedGraphError, DuplicateNameError,
                FeedbackUnavailableError, NonFiniteInputError, PartitionError, SingularPartitionError,
                UnknownVariableError, VirtualChainError):
        assert issubclass(cls, KinematicsError)
