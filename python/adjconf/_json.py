"""Reports as JSON: numpy arrays as lists, non-finite numbers as null
(JSON has no NaN or infinity), shared by the CLI and the sweeps."""

from __future__ import annotations

import math
from typing import Any


def json_safe(value: Any) -> Any:
    """`value` with arrays turned into lists and NaN / ±inf into None, at
    any depth of dicts, lists and tuples."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value
