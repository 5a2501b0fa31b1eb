"""The base of every configuration model: strict validation, and the field types and
plausible-range marker shared by the sections."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field


def _plausible(lo: float, hi: float, note: str = "") -> dict[str, Any]:
    """The ``json_schema_extra`` of a field: its plausible range [lo, hi] in the field's unit
    (each entry's, for a list), with a short note in physical terms."""
    return {"plausible": (lo, hi), **({"plausible_note": note} if note else {})}


Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class _Model(BaseModel):
    # strict: no silent "1400" -> 1400.0; forbid: a typo in a key is an error, not a default.
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False,
                              validate_assignment=True)
