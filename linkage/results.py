"""Solver status and helpers shared by every frozen result dataclass."""
from __future__ import annotations

import enum
from typing import Any

import numpy as np


class SolverStatus(enum.Enum):
    """Outcome of an analysis, carried by every result."""

    CONVERGED = "converged"
    MAX_ITER = "max_iter"
    SINGULAR_JACOBIAN = "singular_jacobian"
    INFEASIBLE = "infeasible"
    DIVERGED = "diverged"
    STOPPED = "stopped"


def freeze_arrays(obj: Any, *names: str) -> None:
    """Make the named ndarray fields of a frozen dataclass read-only (frozen=True alone does not)."""
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, np.ndarray):
            value.setflags(write=False)


__all__ = ["SolverStatus", "freeze_arrays"]
