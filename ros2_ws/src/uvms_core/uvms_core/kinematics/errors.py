"""Typed exceptions of the screw-theory kinematics core.

Every error raised on bad user input derives from :class:`KinematicsError`, so a
caller (e.g. the guidance node) can catch the whole family with one ``except``
and still branch on the precise cause.
"""
from __future__ import annotations

from typing import Iterable

import numpy as np
import numpy.typing as npt

from uvms_core.errors import UvmsError


class KinematicsError(UvmsError):
    """Base class of all kinematics-core errors."""


class ChainDefinitionError(KinematicsError, ValueError):
    """A joint or sub-chain definition is malformed (bad axis, unsupported joint...)."""


class UnknownVariableError(KinematicsError, KeyError):
    """A variable name (``"chain.joint"``) or chain name is not part of the scene."""

    def __init__(self, name: str, known: Iterable[str] = ()) -> None:
        known = list(known)
        hint = f"; known: {', '.join(known[:12])}{' ...' if len(known) > 12 else ''}" if known else ""
        super().__init__(f"unknown variable or chain {name!r}{hint}")
        self.name = name

    def __str__(self) -> str:  # KeyError would otherwise repr() the message
        return str(self.args[0])


class DuplicateNameError(KinematicsError, ValueError):
    """A sub-chain with the same name already exists in the scene."""


class DisconnectedGraphError(KinematicsError):
    """The motion graph is not connected to the root link (or a removal would disconnect it)."""


class VirtualChainError(KinematicsError):
    """A virtual (Assur) chain would change the mobility of the real chain or has dependent screws.

    Thesis §A.3.2: a virtual chain must be open, have linearly independent normalised
    screws and exactly λ joints (mobility λ), so that it does not alter the mobility of
    the real chain it closes.
    """


class CircuitError(KinematicsError, ValueError):
    """Explicitly given circuits are not closed cycles of the motion graph or are not independent."""


class PartitionError(KinematicsError, ValueError):
    """Infeasible primary/secondary partition (e.g. fewer secondary variables than λl)."""


class SingularPartitionError(KinematicsError):
    """N_s is rank deficient (rank < λl) and damping is disabled."""

    def __init__(self, rank: int, rows: int, condition: float) -> None:
        super().__init__(
            f"N_s is singular: rank {rank} < λl = {rows} (condition number {condition:.3g}); "
            "enable damping (DampingPolicy) or repartition"
        )
        self.rank = rank
        self.rows = rows
        self.condition = condition


class NonFiniteInputError(KinematicsError, ValueError):
    """An input array contains NaN or infinity."""


class FeedbackUnavailableError(KinematicsError):
    """CLIK feedback was requested on a variable whose actual value cannot be measured."""


def require_finite(name: str, values: npt.ArrayLike) -> np.ndarray:
    """Return ``values`` as a float array, raising :class:`NonFiniteInputError` on NaN/inf."""
    arr = np.asarray(values, dtype=float)
    if not np.isfinite(arr).all():
        bad = np.flatnonzero(~np.isfinite(arr.ravel()))
        raise NonFiniteInputError(f"{name} contains non-finite values at flat indices {bad[:8].tolist()}")
    return arr
