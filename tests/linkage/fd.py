"""Finite differences on the configuration manifold (tangent-space steps via model.integrate)."""
from __future__ import annotations

import numpy as np


def fd_jacobian(f, model, q, h=1e-6):
    cols = []
    for e in np.eye(model.nv):
        cols.append((f(model.integrate(q, h * e)) - f(model.integrate(q, -h * e))) / (2 * h))
    return np.column_stack(cols)


def fd_second_along(f, model, q, v, h=1e-4):
    """d^2/dt^2 f(q (+) t v) at t = 0 (constant tangent velocity, zero acceleration)."""
    return (f(model.integrate(q, h * v)) - 2 * f(q) + f(model.integrate(q, -h * v))) / h ** 2
