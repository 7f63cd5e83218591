"""API contract: analyses return frozen results with a status and never mutate their inputs."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import linkage as lk
from linkage import mechanisms as M


def _results(model, q):
    vel = lk.velocity(model, q, {"A": 1.0})
    return [lk.close_loops(model, q, {"A": 0.7}), lk.sweep(model, "A", [0.6, 0.7, 0.8], q),
            vel, lk.acceleration(model, q, vel.v, {"A": 0.0}), lk.mobility(model, q)]


def test_results_are_frozen_and_carry_status():
    model = M.four_bar().compile()
    q = lk.close_loops(model).q
    for res in _results(model, q):
        assert isinstance(res.status, lk.SolverStatus)
        field = dataclasses.fields(res)[0].name
        with pytest.raises((dataclasses.FrozenInstanceError, AttributeError)):
            setattr(res, field, None)
        for f in dataclasses.fields(res):
            val = getattr(res, f.name)
            if isinstance(val, np.ndarray):
                assert not val.flags.writeable, f"{type(res).__name__}.{f.name} is writeable"


def test_analyses_do_not_mutate_inputs():
    model = M.four_bar().compile()
    q = np.array(lk.close_loops(model).q)
    q_before = q.copy()
    design_before = model.design_q.copy()
    _results(model, q)
    np.testing.assert_array_equal(q, q_before)
    np.testing.assert_array_equal(model.design_q, design_before)


def test_closure_error_carries_the_result():
    model = M.four_bar(0.4, 0.3, 0.35, 0.5, crank=0.5).compile()
    res = lk.close_loops(model, inputs={"A": np.pi})
    with pytest.raises(lk.ClosureError) as info:
        res.raise_if_failed()
    assert info.value.result is res
    assert res.residual.shape == (model.n_constraints,)
