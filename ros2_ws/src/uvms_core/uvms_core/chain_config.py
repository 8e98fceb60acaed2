"""The partition an active-chain message selects, read without ROS (thesis Eqs. 6.1, 7.2).

:class:`ChainConfig` is what guidance takes from ``uvms_msgs/ActiveChain``:
its revision, primary variables, the pseudo-inverse weights of Eq. 6.1 (with
a :class:`WeightBlend` after a smooth switch), the CLIK gains of Eq. 7.2 and
the run-time chains of a reconfiguration (:func:`runtime_chains`). A message
that does not fit is a :class:`GuidanceInputError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Sequence

from uvms_core.errors import UvmsError
from uvms_core.lockstep import require_finite_values
from uvms_core.poses import PoseError, matrix_from_pose
from uvms_core.reconfiguration import RuntimeChain


class GuidanceInputError(UvmsError, ValueError):
    """An input of guidance does not fit its scenario (the message says how)."""


def smoothstep(tau: float) -> float:
    """Quintic 0 → 1 on τ ∈ [0, 1] with zero first and second derivatives at both ends (clamped outside)."""
    tau = min(max(tau, 0.0), 1.0)
    return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)


@dataclass(frozen=True)
class WeightBlend:
    """Geometric blend of the pseudo-inverse weights of Eq. 6.1, ``w(t) = w_0^{1−s} w_1^{s}``.

    ``s = smoothstep((t − start) / duration)``: the weights leave ``initial`` and
    reach ``final`` with zero rate at both ends, so the weighted solution changes
    without a jump when a switch changes them (smooth switching).
    """

    start: float                 # s
    duration: float              # s, > 0
    initial: dict[str, float]
    final: dict[str, float]

    def at(self, t: float) -> dict[str, float]:
        """Weights at time ``t`` (s): ``initial`` before the start, exactly ``final`` from the end on."""
        if self.done(t):
            return dict(self.final)
        s = smoothstep((t - self.start) / self.duration)
        return {v: math.exp((1.0 - s) * math.log(self.initial[v]) + s * math.log(w)) for v, w in self.final.items()}

    def done(self, t: float) -> bool:
        """Whether the blend has reached its final weights at ``t`` (s)."""
        return t >= self.start + self.duration - 1e-12


def runtime_chains(msg: Any) -> tuple[RuntimeChain, ...]:
    """The run-time chains an active-chain message describes (``added_chain_*`` fields)."""
    names = list(msg.added_chain_names)
    columns = (list(msg.added_chain_kinds), list(msg.added_chain_bases), list(msg.added_chain_ends))
    poses = list(msg.added_chain_mounts)
    if any(len(c) != len(names) for c in columns) or len(poses) != len(names):
        raise GuidanceInputError(f"active chain describes {len(names)} added chains with "
                                 f"{[len(c) for c in columns]} kinds/bases/ends and {len(poses)} mount poses")
    try:
        mounts = [matrix_from_pose(pose) for pose in poses]
    except PoseError as error:
        raise GuidanceInputError(f"active chain: an added chain mount is not a rigid transform: {error}") from None
    owner = list(msg.subchain_of_variable)
    variables = list(msg.variable_names)
    return tuple(RuntimeChain.with_mount(name, kind, base, end or None, mount,
                                         [v for v, c in zip(variables, owner) if c == name])
                 for name, kind, base, end, mount in zip(names, *columns, mounts))


@dataclass(frozen=True)
class ChainConfig:
    """The partition an active-chain message selects (names are scenario variable names)."""

    revision: int
    variable_names: list[str]
    primary: list[str]                  # column order
    weights: dict[str, float]           # secondary weights of Eq. 6.1 (1 when absent)
    clik_gains: dict[str, float]        # K_p of Eq. 7.2, 1/s, primary variables only
    blend: WeightBlend | None = None    # smooth switching: weights blending into ``weights``
    added_chains: tuple[RuntimeChain, ...] = ()  # reconfiguration: run-time chains, in the order added

    @classmethod
    def from_message(cls, msg: Any) -> "ChainConfig":
        """Build from a ``uvms_msgs/ActiveChain`` (any object with its fields)."""
        config = cls.from_columns(msg.revision, msg.variable_names, msg.primary_mask, msg.weights, msg.clik_gains,
                                  msg.initial_weights, msg.weight_blend_start, msg.weight_blend_duration)
        return replace(config, added_chains=runtime_chains(msg))

    @classmethod
    def from_columns(cls, revision: int, names: Sequence[str], primary_mask: Sequence[bool],
                     weights: Sequence[float], gains: Sequence[float], initial_weights: Sequence[float] = (),
                     blend_start: float = 0.0, blend_duration: float = 0.0) -> "ChainConfig":
        """Build from the per-column arrays of ``uvms_msgs/ActiveChain``; lengths must agree.

        ``blend_duration`` > 0 blends the weights from ``initial_weights`` (s of sim time from ``blend_start``).
        """
        names = list(names)
        if not (len(primary_mask) == len(weights) == len(gains) == len(names)):
            raise GuidanceInputError(f"active chain arrays differ in length: {len(names)} names, "
                                     f"{len(primary_mask)} primary flags, {len(weights)} weights, {len(gains)} gains")
        w = require_finite_values("active chain weights", names, weights)
        k = require_finite_values("active chain CLIK gains", names, gains)
        if not all(v > 0.0 for v in w):
            raise GuidanceInputError(f"active chain weights must be positive, got {list(w)}")
        blend = None
        if not (math.isfinite(blend_duration) and blend_duration >= 0.0 and math.isfinite(blend_start)):
            raise GuidanceInputError(f"weight blend start {blend_start} s / duration {blend_duration} s are not "
                                     "a finite time and a duration of 0 or more")
        if blend_duration > 0.0:
            if len(initial_weights) != len(names):
                raise GuidanceInputError(f"active chain blends weights but has {len(initial_weights)} initial "
                                         f"weights for {len(names)} variables")
            w0 = require_finite_values("active chain initial weights", names, initial_weights)
            if not all(v > 0.0 for v in w0):
                raise GuidanceInputError(f"active chain initial weights must be positive, got {list(w0)}")
            blend = WeightBlend(float(blend_start), float(blend_duration), dict(zip(names, map(float, w0))),
                                dict(zip(names, map(float, w))))
        return cls(int(revision), names, [n for n, p in zip(names, primary_mask) if p],
                   {n: float(v) for n, v in zip(names, w) if v != 1.0},
                   {n: float(v) for n, v in zip(names, k) if v != 0.0}, blend)
