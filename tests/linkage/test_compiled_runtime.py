"""linkage.compiled_fns.runtime: a function bound to a Data's buffers gives what CasADi's ordinary
call and Pinocchio give; functions are built once per model and timed once; each Data has buffers
of its own, so two workspaces of one model never overwrite each other's results."""
from __future__ import annotations

import numpy as np

from linkage.compiled_fns.functions import mass_matrix
from linkage.compiled_fns.runtime import FUNCTION_CACHE, BuildCosts, bound

from models import chain_with


def _model():
    """Three massive bodies on spherical, revolute and cylindric joints, one cut joint."""
    return chain_with("revolute", reverse_tree=False).compile()


def test_bound_mass_matrix_matches_casadi_call_and_pinocchio_crba():
    model = _model()
    data = model.create_data()
    fn = bound(data, *mass_matrix())
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = model.integrate(model.design_q, 0.2 * rng.standard_normal(model.nv))
        (M_bound,) = [m.copy() for m in fn(q)]
        M_casadi = np.array(fn.fn(q))                       # CasADi's own call with numpy input
        M_pin = model.tree.mass_matrix(q, data.pin)         # pin.crba
        assert M_bound.shape == (model.nv, model.nv)
        np.testing.assert_allclose(M_bound, M_casadi, rtol=0, atol=1e-15)
        assert np.max(np.abs(M_bound - M_pin)) < 1e-12 * np.max(np.abs(M_pin))


def test_functions_are_built_once_per_model_and_buffers_are_per_data():
    model = _model()
    FUNCTION_CACHE.clear()
    first, again = BuildCosts(), BuildCosts()
    d1, d2 = model.create_data(), model.create_data()
    f1 = bound(d1, *mass_matrix(), costs=first)
    assert first.build_s > 0.0 and first.compile_s == 0.0
    assert bound(d1, *mass_matrix()) is f1                  # kept in the Data
    f2 = bound(d2, *mass_matrix(), costs=again)
    assert again.total_s == 0.0                             # the model's function is reused ...
    assert f2 is not f1 and f2.fn is f1.fn                  # ... with buffers of its own
    q1 = model.design_q
    q2 = model.integrate(model.design_q, np.full(model.nv, 0.3))
    M1 = f1(q1)[0]
    M2 = f2(q2)[0]
    assert np.max(np.abs(M1 - M2)) > 1e-3 * np.max(np.abs(M1))   # different states, different answers
    np.testing.assert_allclose(M1, model.tree.mass_matrix(q1, d1.pin), atol=1e-12)
