"""The three-body knee (seed 000 section 3.5): geometry, start closure, the kicking run, the CLI."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import linkage as lk
from knee_models import engin_2d as E
from knee_models import patella_2d as P


@pytest.fixture(scope="module")
def kick():
    """The default kick: the physiological set-up, every bundle slack in its 55 deg start state."""
    return P.kick(dt_s=5e-4)


def test_groove_polynomial_is_the_seed004_circle():
    c = np.polynomial.Polynomial(P.groove_coefficients())
    a = np.radians(np.linspace(-60, 60, 50))
    R = P.PATELLA_GEOMETRY.groove_radius_m
    assert np.max(np.abs(c(R * np.sin(a)) - R * np.cos(a))) < 5e-5


@pytest.mark.parametrize("setup", [E.SCHUTTE_PROJECTED, E.ENGIN_MOEINZADEH_1983], ids=["default", "1983"])
def test_start_configuration_closes_with_the_patellar_ligament_just_slack(setup):
    k = P.build_three_body_knee(ligaments=setup)
    assert k.closure_residual < 1e-10 and k.setup is setup
    assert 0.04 < k.slack_lengths_m["patellar_ligament"] < 0.08        # a plausible patellar ligament [m]
    ev = {e.name: e for e in lk.evaluate_loads(k.model, k.q0, np.zeros(k.model.nv)).elements}
    assert ev["patellar_ligament"].force == 0.0
    u, _ = P.start_tibial_contact_u(setup)
    assert float(lk.contact_parameters(k.model, k.q0)[P.TF_PAIR][1][0]) == pytest.approx(u, abs=1e-6)
    for name in setup.ligament_names:                                   # every bundle slack at the 55 deg start
        assert ev[name].force < 1e-9, name


def test_kick_runs_and_extends_the_knee(kick):
    assert kick.converged, kick.message
    assert kick.flexion_deg[0] == pytest.approx(55.0)
    assert kick.min_flexion_deg < 15.0                 # seed: 55 -> 5.5 deg within the pulse
    assert kick.max_closure_residual < 1e-8
    # unilateral contacts and tension-only ligaments: never tensile / compressive
    assert np.min(kick.tibiofemoral_force_N) > -E.RELEASE_FORCE_N
    assert np.min(kick.patellofemoral_force_N) > -E.RELEASE_FORCE_N
    for name, f in kick.ligament_forces_N.items():
        assert np.min(f) >= 0.0, name
    assert np.min(kick.patellar_ligament_force_N) >= 0.0
    assert set(kick.peak_group_forces_N) == set(E.SCHUTTE_PROJECTED.groups)


def test_acceleration_equals_the_tibial_moment_balance(kick):
    """d omega / dt of the simulation equals I^-1 x (sum of moments on the tibia about its mass centre
    from the element forces and the TF contact force at that instant) - two independent routes."""
    fd = kick.tibial_angular_acceleration_rad_s2[1:-1]          # one-sided differences at the ends
    bal = kick.tibial_angular_acceleration_balance_rad_s2[1:-1]
    scale = np.max(np.abs(bal))
    assert np.max(np.abs(fd - bal)) < 0.08 * scale            # central differences at 5e-4 s under the ringing
    assert np.corrcoef(fd, bal)[0, 1] > 0.99


def test_quadriceps_phase_acceleration_is_the_patellar_ligament_moment(kick):
    """Before the first ligament engages, the only forces on the tibia are the patellar ligament
    (+ its damper) and the frictionless TF contact: alpha = (M_PL,com - s n.F) / (I + m s^2).
    Recomputed here from positions and the patellar force only."""
    t_eng = kick.first_ligament_engagement_s
    assert t_eng is not None and 0.005 < t_eng < 0.06
    phase = (kick.t_s < t_eng) & (kick.t_s > 0.0)
    assert np.count_nonzero(phase) > 5
    knee = P.build_three_body_knee(quadriceps=lk.DecayingSinePulse(P.KICK_QUADRICEPS_N, P.KICK_DURATION_S))
    res = lk.simulate(knee.model, knee.q0, None, t_eng - 1e-3, kick.dt_s,
                      lk.SimulationOptions(method="mde", integrator="rk4", unilateral=(P.TF_PAIR, P.PF_PAIR)))
    m, I = knee.tibia_mass_kg, knee.tibia_inertia_kg_m2
    pred = []
    for tk, q, v in zip(res.t, res.q, res.v):
        R, p = lk.body_poses(knee.model, q)["tibia"]
        u = float(lk.contact_parameters(knee.model, q)[P.TF_PAIR][1][0])
        g, dg, _, _ = E.TIBIA_CURVE.derivatives(u)
        r_c = R @ np.array([u, g, 0.0])
        n = R @ np.array([-dg, 1.0, 0.0])
        n /= np.linalg.norm(n)
        pts = lk.point_positions(knee.model, q, ["patella_apex", "tuberosity"])
        e = (pts["patella_apex"] - pts["tuberosity"]) / np.linalg.norm(pts["patella_apex"] - pts["tuberosity"])
        F = sum(x.force for x in lk.evaluate_loads(knee.model, q, v, t=float(tk)).elements
                if x.name.startswith("patellar_ligament")) * e
        s = np.cross(r_c, n)[2]
        pred.append((np.cross(pts["tuberosity"] - p, F)[2] - s * (n @ F)) / (I + m * s * s))
    pred = np.array(pred)
    # against the solver's accelerations at the same instants: only the neglected velocity terms remain
    bal = kick.tibial_angular_acceleration_balance_rad_s2[: pred.size]
    assert np.max(np.abs(bal - pred)) < 0.03 * np.max(np.abs(pred)) + 2.0


def test_raw_and_band_limited_peaks_with_their_assumptions_stated(kick):
    s = kick.summary()
    assert s["raw_peak_tibial_angular_acceleration_rad_s2"] == kick.peak_tibial_angular_acceleration_rad_s2
    band = s["band_limited_peak_tibial_angular_acceleration_rad_s2"]
    assert band is not None and 0.0 < band <= s["raw_peak_tibial_angular_acceleration_rad_s2"]
    assert s["band_limit_Hz"] == P.ACCELERATION_FILTER_CUTOFF_HZ
    assert "ASSUMED" in s["quadriceps_envelope"] and "Lenhart" in s["patellar_ligament_k_source"]
    assert s["patellar_ligament_k_N"] == 6 * 3000.0                    # the cited tendon, 6 strands x 3000 N/strain
    json.dumps(s, allow_nan=False)


def test_patello_femoral_force_above_tibio_femoral_as_in_the_seed(kick):
    share = np.mean(kick.patellofemoral_force_N > kick.tibiofemoral_force_N)
    assert share == pytest.approx(kick.patellofemoral_above_tibiofemoral_share)
    assert share > 0.5 and kick.peak_patellofemoral_force_N > kick.peak_tibiofemoral_force_N


def test_kick_result_is_frozen_and_rejects_bad_input(kick):
    with pytest.raises(ValueError):
        kick.tibial_angular_acceleration_balance_rad_s2[0] = 0.0
    with pytest.raises(ValueError):
        kick.ligament_forces_N["LCL"][0] = 0.0
    with pytest.raises(TypeError):
        kick.ligament_forces_N["LCL"] = np.zeros(3)        # type: ignore[index]
    with pytest.raises(lk.ModelError):
        P.kick(amplitude_N=-1.0)


def test_cli_kick_json():
    proc = subprocess.run([sys.executable, "-m", "arthrolab", "knee", "kick", "--dt", "1e-3", "--t-end", "0.04", "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    for key in ("raw_peak_tibial_angular_acceleration_rad_s2", "band_limited_peak_tibial_angular_acceleration_rad_s2",
                "peak_tibiofemoral_force_N", "peak_patellofemoral_force_N"):
        assert doc[key] > 0
    assert doc["setup"] == E.DEFAULT_SETUP.name and doc["band_limit_Hz"] > 0 and doc["start_rule"]


def test_kick_figure(kick, tmp_path):
    from knee_models import figures_2d
    path = figures_2d.plot_kick(kick, str(tmp_path / "kick.png"))
    assert (tmp_path / "kick.png").stat().st_size > 10_000 and path.endswith("kick.png")
