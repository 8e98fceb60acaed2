"""1-DOF joints (edges of the motion graph, thesis §3.3 and §A.2.2).

A joint is described by its normalised screw in the frame of its sub-chain's base, in the
sub-chain's reference configuration (all variables zero), as required by the successive
screw displacement method (Eq. A.10).  Revolute magnitudes are angles (rad), prismatic
magnitudes are lengths (m).
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
import numpy.typing as npt

from .errors import ChainDefinitionError
from .screws import prismatic_screw, revolute_screw


class JointKind(str, Enum):
    """Type of a 1-DOF joint: pitch h = 0 (revolute) or h = ∞ (prismatic)."""

    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"


@dataclass(frozen=True)
class Joint:
    """A 1-DOF joint: local variable name, kind, normalised screw ``[ω; v]`` and optional limits."""

    name: str
    kind: JointKind
    screw: tuple[float, float, float, float, float, float]
    lower: float = -np.inf
    upper: float = np.inf

    def __post_init__(self) -> None:
        if not self.name or "." in self.name:
            raise ChainDefinitionError(f"joint name {self.name!r} must be non-empty and contain no '.'")
        if not self.lower <= self.upper:
            raise ChainDefinitionError(f"joint {self.name!r}: lower limit {self.lower} > upper limit {self.upper}")

    @classmethod
    def revolute(cls, name: str, axis: npt.ArrayLike, point: npt.ArrayLike = (0.0, 0.0, 0.0),
                 lower: float = -np.inf, upper: float = np.inf) -> "Joint":
        """Revolute joint about unit ``axis`` through ``point`` (Eq. A.4: ``[s; s_o × s]``)."""
        return cls(name, JointKind.REVOLUTE, tuple(revolute_screw(axis, point)), lower, upper)

    @classmethod
    def prismatic(cls, name: str, axis: npt.ArrayLike, lower: float = -np.inf, upper: float = np.inf) -> "Joint":
        """Prismatic joint along unit ``axis`` (Eq. A.5: ``[0; s]``)."""
        return cls(name, JointKind.PRISMATIC, tuple(prismatic_screw(axis)), lower, upper)
