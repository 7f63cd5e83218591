"""Shared plumbing for the analyses: input (driver) rows and stacked systems."""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..compiled import Data, Model
from ..constraints import joint_variable_rows, residual_and_jacobian, scaled
from ..exceptions import ModelError
from ..spatial import wrap_angle

FloatArray = NDArray[np.float64]


def normalise_inputs(model: Model, inputs: Mapping[str, Any] | None) -> tuple[list[str], FloatArray]:
    """Joint names and the stacked target values (SI) of ``inputs`` (name -> value or values)."""
    names: list[str] = []
    targets: list[FloatArray] = []
    for name, val in (inputs or {}).items():
        rec = model.record(name)
        x = np.atleast_1d(np.asarray(val, dtype=float))
        dof = rec.type.dof
        if dof == 0:
            raise ModelError(f"joint {name!r} is rigid and has no variable to drive")
        if x.shape != (dof,):
            raise ModelError(f"input {name!r}: joint has {dof} variables, got {x.size} values")
        if not np.isfinite(x).all():
            raise ModelError(f"input {name!r}: non-finite value {val!r}")
        names.append(name)
        targets.append(x)
    return names, np.concatenate(targets) if targets else np.zeros(0)


def split_by_joint(model: Model, names: Sequence[str], stacked_values: FloatArray) -> dict[str, FloatArray]:
    """The stacked per-variable ``stacked_values`` of the joints ``names`` (in that order), as one
    array per joint (views)."""
    out: dict[str, FloatArray] = {}
    k = 0
    for n in names:
        dof = model.record(n).type.dof
        out[n] = stacked_values[k:k + dof]
        k += dof
    return out


def driver_rows(model: Model, q: FloatArray, names: list[str], targets: FloatArray, data: Data
                ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Residual (k,) [rad | m] (angles wrapped to (-pi, pi]), Jacobian (k, nv), angle mask."""
    if not names:
        return np.zeros(0), np.zeros((0, model.nv)), np.zeros(0, dtype=bool)
    x, D, is_angle = joint_variable_rows(model, q, names, data)
    r = x - targets
    r = np.where(is_angle, wrap_angle(r), r)
    return r, D, is_angle


def stacked(model: Model, q: FloatArray, names: list[str], targets: FloatArray, data: Data
            ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Closure + driver residual and Jacobian, raw (SI) and unit-free (scaled) versions:
    returns (F, JF, F_scaled, JF_scaled)."""
    r, J = residual_and_jacobian(model, q, data)
    rd, D, is_angle = driver_rows(model, q, names, targets, data)
    F = np.concatenate([r, rd])
    JF = np.vstack([J, D])
    L = model.length_scale
    row_s = np.concatenate([np.where(model.row_is_length, 1.0 / L, 1.0), np.where(is_angle, 1.0, 1.0 / L)])
    col_s = np.where(model.col_is_length, L, 1.0)
    return F, JF, F * row_s, JF * row_s[:, None] * col_s[None, :]


def column_scale(model: Model) -> FloatArray:
    return np.where(model.col_is_length, model.length_scale, 1.0)


def numerical_rank(singular_values: FloatArray, rtol: float) -> int:
    if singular_values.size == 0:
        return 0
    smax = float(singular_values[0])
    if smax == 0.0:
        return 0
    return int(np.sum(singular_values > rtol * max(smax, 1.0)))


__all__ = ["normalise_inputs", "driver_rows", "stacked", "column_scale", "numerical_rank", "scaled"]
