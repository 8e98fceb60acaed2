"""The chain library (``uvms_core/chains/<name>.yaml``) and each chain's parameters typed by its chain type."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Iterable, Literal

import yaml
from pydantic import Field, ValidationError

from .base import _Strict
from .checks import _link_chain
from .errors import KeyPath, _Problem, _pydantic_problem
from .files import FileLimitError, read_bounded
from .limits import MAX_SCENARIO_BYTES
from .schema import CHAIN_PARAMS, FIXED_DOF, VIRTUAL_CHAIN_TYPES, ChainSpec, ScenarioSpec, _SerialParams
from .yaml_lines import load_bounded


@dataclass(frozen=True)
class ResolvedChain:
    """A chain of the scenario with its library entry applied and its parameters typed."""

    spec: ChainSpec
    type: str
    params: _Strict
    limits: dict[str, list[float]]

    @property
    def name(self) -> str:
        """The chain's name in the scene."""
        return self.spec.name

    @property
    def virtual(self) -> bool:
        """Virtual chains (task, grasp, obstacle) carry no hardware joints."""
        return self.type in VIRTUAL_CHAIN_TYPES


class LibraryEntry(_Strict):
    """A reusable chain of ``uvms_core/chains/<name>.yaml``: type, parameters, joint limits by joint index."""

    description: str = ""
    type: Literal[tuple(CHAIN_PARAMS)]  # type: ignore[valid-type]
    params: dict[str, Any] = Field(default_factory=dict)
    limits: list[Annotated[list[float], Field(min_length=2, max_length=2)]] | None = None


def default_library_dirs(scenario_file: Path) -> list[Path]:
    """Where a scenario's ``library:`` chains are looked up: ``chains/`` beside its folder, then beside
    it, then the suite's own bank (:func:`suite_chain_library`), so a scenario kept anywhere can use it."""
    folder = scenario_file.resolve().parent
    dirs = [folder.parent / "chains", folder / "chains"]
    bank = suite_chain_library()
    return dirs + ([bank] if bank is not None and bank not in dirs else [])


def suite_chain_library() -> Path | None:
    """The suite's bank of chains: ``share/uvms_core/chains`` of the installed package, else
    ``chains/`` beside the ``uvms_core`` Python package of the source tree this module is in
    (None when neither exists)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        installed = Path(get_package_share_directory("uvms_core")) / "chains"
    except (PackageNotFoundError, OSError):  # not installed, or no ROS environment at all
        installed = None
    source = Path(__file__).resolve().parents[2] / "chains"
    return next((d for d in (installed, source) if d is not None and d.is_dir()), None)


def _library_entry(name: str, dirs: Iterable[Path], key_path: KeyPath) -> tuple[LibraryEntry, Path]:
    searched = []
    for folder in dirs:
        path = folder / f"{name}.yaml"
        searched.append(str(folder))
        if path.is_file():
            try:
                data, _ = load_bounded(read_bounded(path, MAX_SCENARIO_BYTES, "MAX_SCENARIO_BYTES"))
                return LibraryEntry.model_validate(data), path
            except (yaml.YAMLError, ValidationError, FileLimitError) as error:
                raise _Problem(key_path, f"library chain {name!r} ({path}) is malformed: {error}") from None
    raise _Problem(key_path, f"no library chain {name!r} in {searched}")


def _expected_dof(chain_type: str, params: _Strict, order: int) -> int | None:
    """Number of variables a chain type has (None: known only once the URDF is read)."""
    if chain_type in FIXED_DOF:
        return FIXED_DOF[chain_type]
    if chain_type in VIRTUAL_CHAIN_TYPES:
        return order
    if isinstance(params, _SerialParams):
        return params.link_count()
    return None


def _resolve_chains(spec: ScenarioSpec, library_dirs: list[Path]) -> list[ResolvedChain]:
    order = 3 if spec.screw_system == "planar" else 6
    closed_on = {_link_chain(c.base) for c in spec.chains if c.end is not None}
    resolved = []
    for i, chain in enumerate(spec.chains):
        limits = dict(chain.limits)
        if chain.library is not None:
            entry, _ = _library_entry(chain.library, library_dirs, ("chains", i, "library"))
            chain_type = entry.type
            params_data = {**entry.params, **chain.params}
            if entry.limits is not None:
                if len(entry.limits) != len(chain.variables):
                    raise _Problem(("chains", i, "variables"), f"library chain {chain.library!r} has "
                                   f"{len(entry.limits)} joints but {len(chain.variables)} variables are named")
                limits = {**dict(zip(chain.variables, entry.limits)), **limits}
        else:
            chain_type, params_data = str(chain.type), chain.params
        try:
            params = CHAIN_PARAMS[chain_type].model_validate(params_data)
        except ValidationError as error:
            sub_path, reason = _pydantic_problem(error.errors()[0], params_data)
            raise _Problem(("chains", i, "params", *sub_path), f"{reason} (chain type {chain_type})") from None
        dof = _expected_dof(chain_type, params, order)
        if dof is not None and dof != len(chain.variables):
            raise _Problem(("chains", i, "variables"),
                           f"a {chain_type} chain has {dof} variables here, {len(chain.variables)} are named")
        if chain_type in VIRTUAL_CHAIN_TYPES and chain.end is None and chain.name not in closed_on:
            raise _Problem(("chains", i, "end"), f"virtual chain {chain.name!r} leads nowhere: give 'end' to close "
                           "a circuit, or base a closing chain (e.g. a grasp) on it")
        if spec.screw_system == "planar" and (chain.mount.z, chain.mount.roll, chain.mount.pitch) != (0.0, 0.0, 0.0):
            raise _Problem(("chains", i, "mount"), "a planar scene's mounts have only x, y and yaw")
        resolved.append(ResolvedChain(chain, chain_type, params, limits))
    return resolved
