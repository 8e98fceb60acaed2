"""Screw-theory kinematics core (Davies' method) for UVMS motion planning — pure Python, no ROS.

Method: Rocha (2012), PhD thesis, UFSC — successive screw displacements (App. A), motion
graph and circuit matrix, network matrix N = [D diag(B_1); …; D diag(B_l)] (A.17),
partitioning (3.32–3.34, 6.1), composition of sub-chains (§4.2) and CLIK (7.2–7.3).

Typical guidance tick::

    scene.set_positions(q)                      # or set_position_values(idx, values)
    result = solver.solve(qdot_primary)         # SolveResult: q̇_s, condition, rank, residual
    # or integrator.step(t, dt, reference)      # Euler / RK4 with CLIK or error chains
    scene.closure_errors()                      # (l, λ) closure residual per circuit
"""
from .errors import (
                     ChainDefinitionError,
                     CircuitError,
                     DisconnectedGraphError,
                     DuplicateNameError,
                     FeedbackUnavailableError,
                     KinematicsError,
                     NonFiniteInputError,
                     PartitionError,
                     SingularPartitionError,
                     UnknownVariableError,
                     VirtualChainError,
)
from .integration import ClikIntegrator, ErrorChainClosure, StepResult
from .joints import Joint, JointKind
from .layout import ROOT, Connection, VariableInfo
from .motion_graph import MotionGraph
from .network import mobility, network_matrix_dense
from .partition import Partition
from .reference import QuinticPath
from .scene import Scene
from .screws import (
                     PLANAR,
                     SPATIAL,
                     ScrewSystem,
                     homogeneous,
                     planar_pose,
                     pose_error,
                     prismatic_screw,
                     revolute_screw,
                     rodrigues,
                     screw_displacement,
                     screw_transform,
                     transform_screws,
                     translation,
                     wrap_angle,
)
from .solver import DampingPolicy, DaviesSolver, JointLimitObjective, NullSpaceObjective, SolveResult
from .subchains import (
                     ChainRole,
                     SubChain,
                     planar_cartesian,
                     planar_polar,
                     planar_serial,
                     serial_from_dh,
                     serial_from_screws,
                     spatial_cartesian_rpy,
                     spatial_spherical,
                     vehicle_6dof,
                     vehicle_planar,
)
from .urdf import serial_from_urdf

__all__ = [
    "ChainDefinitionError", "CircuitError", "DisconnectedGraphError", "DuplicateNameError", "FeedbackUnavailableError",
    "KinematicsError", "NonFiniteInputError", "PartitionError", "SingularPartitionError", "UnknownVariableError",
    "VirtualChainError", "ClikIntegrator", "ErrorChainClosure", "StepResult", "Joint", "JointKind", "MotionGraph",
    "mobility", "network_matrix_dense", "Partition", "QuinticPath", "ROOT", "Connection", "Scene", "VariableInfo",
    "PLANAR", "SPATIAL", "ScrewSystem", "homogeneous", "planar_pose", "pose_error", "prismatic_screw", "revolute_screw",
    "rodrigues", "screw_displacement", "screw_transform", "transform_screws", "translation", "wrap_angle",
    "DampingPolicy", "DaviesSolver", "JointLimitObjective", "NullSpaceObjective", "SolveResult", "ChainRole",
    "SubChain", "planar_cartesian", "planar_polar", "planar_serial", "serial_from_dh", "serial_from_screws",
    "spatial_cartesian_rpy", "spatial_spherical", "vehicle_6dof", "vehicle_planar", "serial_from_urdf",
]
