"""Base of the scenario schema: the strict model every node derives from and the common field types."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

SCHEMA_VERSION = 1
NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"
WORLD = "world"


class _Strict(BaseModel):
    """Base of every schema node: no unknown keys, no type coercion, no NaN/inf."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


Name = Annotated[str, Field(pattern=NAME_PATTERN, max_length=64)]
PositiveFloat = Annotated[float, Field(gt=0.0)]
