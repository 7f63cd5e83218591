"""One-document JSON output for the knee_models subcommands (no NaN, numpy types converted)."""
from __future__ import annotations

import json
import math
import sys
from typing import Any

import numpy as np


def clean(x: Any) -> Any:
    """JSON-ready copy: numpy scalars and arrays to Python, non-finite floats to None."""
    if isinstance(x, dict):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return clean(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def emit(doc: dict[str, Any], indent: int = 2) -> None:
    """Write ``doc`` as the single JSON document on stdout."""
    json.dump(clean(doc), sys.stdout, indent=indent, allow_nan=False)
    sys.stdout.write("\n")
