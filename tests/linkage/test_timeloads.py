"""Waveforms of linkage.timeloads: values, impulses, validation."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

import linkage as lk
from linkage.timeloads import DecayingSinePulse, HalfSinePulse, RectangularPulse, TabulatedLoad


def test_pulse_values_and_impulses():
    rect = RectangularPulse(40.0, 0.05, start=0.01)
    assert rect(0.0) == 0.0 and rect(0.01) == 40.0 and rect(0.0599) == 40.0 and rect(0.0601) == 0.0
    assert quad(rect, 0, 0.1, points=[0.01, 0.06])[0] == pytest.approx(rect.impulse())
    half = HalfSinePulse(10.0, 0.2)
    assert half(0.1) == pytest.approx(10.0) and half(-0.01) == 0.0 and half(0.21) == 0.0
    assert quad(half, 0, 0.2)[0] == pytest.approx(half.impulse())
    dec = DecayingSinePulse(100.0, 0.1, decay_time=0.05)
    t = 0.03
    assert dec(t) == pytest.approx(100.0 * np.exp(-t / 0.05) * np.sin(np.pi * t / 0.1))
    assert dec(0.1 + 1e-9) == 0.0 and dec(0.0) == 0.0


def test_tabulated_load_interpolates_and_validates():
    tab = TabulatedLoad((0.0, 0.1, 0.3), (0.0, 5.0, 1.0))
    assert tab(0.05) == pytest.approx(2.5) and tab(0.2) == pytest.approx(3.0) and tab(1.0) == 1.0
    with pytest.raises(lk.DataError, match="increase strictly"):
        TabulatedLoad((0.0, 0.0, 1.0), (1.0, 2.0, 3.0))
    with pytest.raises(lk.DataError, match="NaN"):
        TabulatedLoad((0.0, 1.0), (np.nan, 1.0))
    with pytest.raises(lk.ModelError, match="duration must be positive"):
        RectangularPulse(1.0, 0.0)


def test_time_force_in_body_axes_turns_with_the_body():
    b = lk.LinkageBuilder("arm")
    b.add_body("g", ground=True)
    b.add_body("arm", mass=1.0, com=(0.5, 0, 0), inertia=[1e-3, 0.1, 0.1])
    b.add_joint("R", "revolute", "g", "arm", origin=(0, 0, 0), axis=(0, 0, 1))
    b.add_point("tip", "arm", (1.0, 0.0, 0.0))
    b.add_element(lk.TimeForce("push", "tip", HalfSinePulse(2.0, 1.0), (0.0, 1.0, 0.0), frame="body"))
    model = b.build().compile()
    for angle in (0.0, 0.7):
        q = model.configuration_from_joints({"R": angle})
        Q = lk.evaluate_loads(model, q, t=0.5).Q
        assert Q[0] == pytest.approx(2.0)          # always perpendicular to the arm: torque F * 1 m
