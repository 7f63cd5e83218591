"""The 2D knee pulse (seed 000 section 3.3: the joint opens and closes again) on both backends:
the same contact events within 1e-9 s and the same motion; the recorded ligament forces are those
of the force elements at the recorded states (post-processing reads them, it does not re-evaluate)."""
from __future__ import annotations

import numpy as np
import pytest

import linkage as lk
from knee_models import engin_2d as E
from knee_models import pulse_2d as P


@pytest.fixture(scope="module")
def pulse_knee():
    wave = P.pulse_waveform("rectangular", 100.0, 0.15)
    load = lk.TimeForce("pulse", "tibia_com", wave, (1.0, 0.0, 0.0), frame="body")
    return E.build_knee(extra_elements=(load,))


def _rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b))) / max(1.0, float(np.max(np.abs(b))))


@pytest.mark.parametrize("method", ["ede", "mde"])
def test_knee_pulse_events_and_motion_agree_on_both_backends(method, pulse_knee):
    opts = E.simulation_options(method, "rk4")
    runs = {be: lk.simulate(pulse_knee.model, pulse_knee.q0, None, 0.15, 1e-3, opts, backend=be).raise_if_failed()
            for be in ("python", "compiled")}
    py, cp = runs["python"], runs["compiled"]
    assert cp.backend == "compiled-vm"
    kinds = [(e.kind, e.pair) for e in py.events]
    assert kinds and [(e.kind, e.pair) for e in cp.events] == kinds
    assert ("release", E.PAIR) in kinds                       # the pulse opens the joint
    assert max(abs(a.t - b.t) for a, b in zip(cp.events, py.events)) < 1e-9
    # Pinocchio's planar integrate (the Python path) loses ~1e-12 m per step when the rotation
    # increment is tiny (1 - cos(2e-10) is 0 in double precision; the compiled integrate uses the
    # series there): ~1e-10 by the first event. An event instant is interpolated from the normal
    # force and moves by ~1e-12 s with such differences, and the plastic impact at re-engagement
    # carries them over (4e-10 in q, 2e-9 in v at this coarse step; 9e-11 at the 1e-4 s step); the
    # velocities of the massless contact parameters follow q through the curvature (~1e-9).
    first = int(np.searchsorted(py.t, py.events[0].t))
    assert _rel(cp.q[:first], py.q[:first]) < 2e-10 and _rel(cp.v[:first], py.v[:first]) < 2e-9
    assert _rel(cp.q, py.q) < 1e-9 and _rel(cp.v, py.v) < 5e-9
    assert _rel(cp.contact_forces[E.PAIR], py.contact_forces[E.PAIR]) < 5e-9
    # the recorded ligament tensions are the elements' own at the recorded states
    model = pulse_knee.model
    data = model.create_data()
    for k in (0, len(cp.t) // 3, len(cp.t) - 1):
        states = {e.name: e for e in lk.evaluate_loads(model, cp.q[k], cp.v[k], t=float(cp.t[k]), data=data).elements}
        for name in pulse_knee.setup.ligament_names:
            assert cp.element_forces[name][k] == pytest.approx(float(states[name].force), rel=1e-12, abs=1e-12)
            assert cp.element_lengths[name][k] == pytest.approx(float(states[name].length), rel=1e-13)


def test_knee_cli_reports_the_backend_and_the_times(capsys):
    import json

    from arthrolab.cli import main
    for argv in (["knee", "pulse", "--dt", "1e-3", "--duration", "0.02"],
                 ["knee", "kick", "--dt", "2e-4", "--duration", "0.02"]):
        for be in ("python", "compiled"):
            assert main(argv + ["--backend", be, "--json"]) == 0
            doc = json.loads(capsys.readouterr().out)
            assert doc["backend"] == ("python" if be == "python" else "compiled-vm")
            assert doc["build_time_s"] >= 0.0 and doc["wall_time_s"] > 0.0 and doc["status"] == "converged"
