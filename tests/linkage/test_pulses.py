"""Finite-duration pulses converge to classical impact theory (seed 000 section 3.4, Figs 3.11-3.13)."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import linkage as lk
from linkage.analysis.pulses import impulse_duration_sweep
from linkage.surfaces import PolynomialCurve

DURATIONS = (0.02, 0.01, 0.005, 0.002, 0.001)
MASS_KG = 2.0
G = 9.81


def rocker_on_bump() -> lk.Linkage:
    """A block on a planar joint whose lower face (y = 3 x^2, outward down) rests on a fixed bump
    (y = -2 x^2, outward up) under gravity: curve-on-curve contact, 2 DOF (slide, rock)."""
    b = lk.LinkageBuilder("rocker_on_bump")
    b.add_body("g", ground=True)
    b.add_body("block", mass=MASS_KG, com=(0.0, 0.1, 0.0), inertia=[0.01, 0.01, 0.01])
    b.add_joint("P", "planar", "g", "block", origin=(0, 0, 0), axis=(0, 0, 1))
    b.add_higher_pair("contact", "block", PolynomialCurve((0.0, 0.0, 3.0), outward=-1), "g",
                      PolynomialCurve((0.0, 0.0, -2.0)))
    b.add_point("hit", "block", (0.0, 0.2, 0.0))
    b.set_gravity((0.0, -G, 0.0))
    return b.build()


@pytest.fixture(scope="module")
def sweep_result():
    lin = rocker_on_bump()
    model = lin.compile()
    q0 = lk.close_loops(model).raise_if_failed().q
    return impulse_duration_sweep(lin, q0, None, point="hit", direction=(1.0, -0.5, 0.0), impulse_Ns=1.0,
                                  durations_s=DURATIONS, t_after_s=0.002, dt=2e-4, contact="contact",
                                  options=lk.SimulationOptions(method="newmark"))


def test_classical_contact_impulse_matches_hand_result(sweep_result):
    # at the design position the contact normal is vertical through the centre of mass: the
    # contact impulse cancels the downward component of the external impulse, 0.5 / sqrt(1.25)
    assert sweep_result.converged
    assert sweep_result.classical_contact_impulse_Ns == pytest.approx(0.5 / np.sqrt(1.25), rel=1e-9)


def test_contact_impulse_and_velocity_converge_to_classical_as_duration_shrinks(sweep_result):
    r = sweep_result
    err_c, err_v = r.contact_impulse_error, r.velocity_error
    assert np.all(np.diff(err_c) < 0), err_c                 # 20, 10, 5, 2, 1 ms: monotonic
    assert np.all(np.diff(err_v) < 0), err_v
    c0 = r.classical_contact_impulse_Ns
    assert err_c[-1] < 0.07 * c0                             # 1 ms: within 7 %
    assert err_v[-1] < 0.01 * np.max(np.abs(r.classical.v_plus))
    # first order in the duration (the weight carried during the pulse, m g tau, dominates)
    np.testing.assert_allclose(err_c[:-1] / err_c[1:], np.array(DURATIONS[:-1]) / DURATIONS[1:], rtol=0.15)
    weight = MASS_KG * G * np.array([run.t_after_pulse_s for run in r.runs])
    assert np.all(np.abs(r.contact_impulse_Ns - c0 - weight) < 0.25 * err_c)


def test_peak_force_grows_and_position_change_vanishes_as_duration_shrinks(sweep_result):
    r = sweep_result
    assert np.all(np.diff(r.peak_contact_force_N) > 0)      # Fig 3.12: grows as 1 / duration
    rot = np.array([abs(run.position_change_pulse["P"][2]) for run in r.runs])
    assert np.all(np.diff(rot) < 0) and rot[-1] < 0.1 * rot[0]   # Fig 3.13: no change in the limit


def test_applied_impulse_is_sampled_exactly_by_every_integrator():
    """With no gravity and a free body the velocity after the pulse is the classical one to
    within the geometry change, for Euler, RK4 and Newmark alike (pulse edges between samples)."""
    b = lk.LinkageBuilder("slider")
    b.add_body("g", ground=True)
    b.add_body("cart", mass=MASS_KG, inertia=[0.01, 0.01, 0.01])
    b.add_joint("X", "prismatic", "g", "cart", origin=(0, 0, 0), axis=(1, 0, 0))
    b.add_point("p", "cart", (0.0, 0.0, 0.0))
    lin = b.build()
    q0 = lin.compile().design_q
    for opts in (lk.SimulationOptions(method="ede", integrator="euler"),
                 lk.SimulationOptions(method="ede", integrator="rk4"), lk.SimulationOptions(method="newmark")):
        r = impulse_duration_sweep(lin, q0, None, point="p", direction=(1, 0, 0), impulse_Ns=0.3,
                                   durations_s=[0.0013], t_after_s=0.0, dt=4e-4, options=opts)
        assert r.runs[0].dt_s == pytest.approx(0.0013 / 4)
        assert r.runs[0].v_after[0] == pytest.approx(0.3 / MASS_KG, rel=1e-12), opts
        assert r.contact is None and r.contact_impulse_Ns.size == 0


def test_result_is_frozen_and_serialisable(sweep_result):
    doc = json.loads(json.dumps(sweep_result.as_dict(), allow_nan=False))
    assert doc["status"] == "converged" and len(doc["runs"]) == len(DURATIONS)
    assert doc["classical"]["contact_impulse_Ns"] == pytest.approx(sweep_result.classical_contact_impulse_Ns)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sweep_result.status = None  # type: ignore[misc]
    with pytest.raises(ValueError):
        sweep_result.runs[0].v_after[0] = 1.0


def test_bad_inputs_raise_model_error():
    lin = rocker_on_bump()
    q0 = lin.compile().design_q
    kw = dict(point="hit", direction=(1, 0, 0), impulse_Ns=1.0, t_after_s=0.0, dt=1e-3)
    with pytest.raises(lk.ModelError, match="unknown higher pair 'knee'"):
        impulse_duration_sweep(lin, q0, None, durations_s=[0.01], contact="knee", **kw)
    with pytest.raises(lk.ModelError, match="durations must be positive"):
        impulse_duration_sweep(lin, q0, None, durations_s=[0.0], **kw)
    with pytest.raises(lk.ModelError, match="unknown point"):
        impulse_duration_sweep(lin, q0, None, durations_s=[0.01], **{**kw, "point": "nowhere"})
