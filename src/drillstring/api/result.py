"""What every analysis result shares: named attributes, a short repr, JSON."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Result", "jsonable"]


def jsonable(value: Any) -> Any:
    """``value`` with NumPy scalars and arrays, paths and non-finite floats made JSON-safe
    (NaN and inf become None, as in the command line's JSON)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


class Result:
    """Base of the analysis results (scipy's ``OptimizeResult`` convention: attributes, not
    string-keyed dicts).  A subclass narrows :meth:`to_dict` (the JSON content) where some
    attributes are not JSON (datasets, models) and, where the analysis has figures, defines
    ``plot(out_dir) -> list[Path]``."""

    def to_dict(self) -> dict:
        """The public attributes (override to leave out what is not JSON)."""
        return {k: v for k, v in vars(self).items() if not k.startswith("_")}

    def to_json(self, indent: int | None = 2) -> str:
        """The result as JSON text: what the command's ``--json`` prints."""
        return json.dumps(jsonable(self.to_dict()), indent=indent)

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={_short(v)}" for k, v in self._repr_fields().items())
        return f"{type(self).__name__}({fields})"

    def _repr_fields(self) -> dict:
        """The few attributes shown by ``repr`` (a subclass narrows them)."""
        return {k: v for k, v in vars(self).items() if not k.startswith("_")}


def _short(v: Any) -> str:
    if isinstance(v, np.ndarray):
        return f"<array {v.shape}>"
    if isinstance(v, dict | list | tuple) and len(v) > 4:
        return f"<{type(v).__name__} of {len(v)}>"
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."
