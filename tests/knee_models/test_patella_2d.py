"""The three-body knee (seed 000 section 3.5): geometry, start closure, the kicking run, the CLI."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from knee_models import patella_2d as P


@pytest.fixture(scope="module")
def kick():
    """The all-slack variant of the kick diagnosis (module notes)."""
    return P.kick(dt_s=5e-4, ligaments=None)


@pytest.fixture(scope="module")
def kick_1993():
    """The default kick: the 1993 ligament set, cruciates just taut at the start."""
    return P.kick(dt_s=5e-4)


def test_groove_polynomial_is_the_seed004_circle():
    c = np.polynomial.Polynomial(P.groove_coefficients())
    a = np.radians(np.linspace(-60, 60, 50))
    R = P.PATELLA_GEOMETRY.groove_radius_m
    assert np.max(np.abs(c(R * np.sin(a)) - R * np.cos(a))) < 5e-5


def test_start_configuration_closes_with_every_ligament_slack():
    import linkage as lk
    k = P.build_three_body_knee(ligaments=None)
    assert k.closure_residual < 1e-10
    assert 0.04 < k.slack_lengths_m["patellar_ligament"] < 0.07      # a plausible patellar ligament [m]
    # slack lengths are measured in the CLOSED start configuration: no element is pre-tensioned
    ev = lk.evaluate_loads(k.model, k.q0, np.zeros(k.model.nv))
    for e in ev.elements:
        if e.kind == "ligament":
            assert e.force == 0.0, e.name


def test_kick_runs_and_extends_the_knee(kick):
    assert kick.converged, kick.message
    assert kick.flexion_deg[0] == pytest.approx(55.0)
    assert 0.0 < kick.min_flexion_deg < 15.0           # seed: 55 -> 5.5 deg within the pulse
    assert kick.flexion_deg[-1] < 15.0                 # it ends extended, not rebounding
    assert kick.max_closure_residual < 1e-8
    # unilateral contacts and tension-only ligaments: never tensile / compressive
    assert np.min(kick.tibiofemoral_force_N) > -1e-6 and np.min(kick.patellofemoral_force_N) > -1e-6
    for name, f in kick.ligament_forces_N.items():
        assert np.min(f) >= 0.0, name
    assert np.min(kick.patellar_ligament_force_N) >= 0.0


def test_acceleration_equals_the_tibial_moment_balance(kick):
    """d omega / dt of the simulation equals I^-1 x (sum of moments on the tibia about its mass centre
    from the element forces and the TF contact force at that instant) - two independent routes."""
    fd = kick.tibial_angular_acceleration_rad_s2[1:-1]          # one-sided differences at the ends
    bal = kick.tibial_angular_acceleration_balance_rad_s2[1:-1]
    scale = np.max(np.abs(bal))
    # central differences at dt 5e-4 under the ~200 Hz ringing: error (w h)^2 / 6 ~ 7 % of its amplitude
    assert np.max(np.abs(fd - bal)) < 0.06 * scale
    assert np.corrcoef(fd, bal)[0, 1] > 0.995


def test_quadriceps_phase_acceleration_is_the_patellar_ligament_moment(kick):
    """Before the first ligament engages, the only forces on the tibia are the patellar ligament
    (+ its damper) and the frictionless TF contact: alpha = (M_PL,com - s n.F) / (I + m s^2).
    Recomputed here from positions and the patellar force only."""
    import linkage as lk
    from knee_models import engin_2d as E
    knee = P.build_three_body_knee(quadriceps=lk.DecayingSinePulse(P.KICK_QUADRICEPS_N, P.KICK_DURATION_S),
                                   ligaments=None)
    t_eng = kick.first_ligament_engagement_s
    assert kick.first_engaged_ligament == "ACL" and 0.01 < t_eng < 0.06
    res = lk.simulate(knee.model, knee.q0, None, t_eng - 1e-3, kick.dt_s,
                      lk.SimulationOptions(method="mde", integrator="rk4", unilateral=(P.TF_PAIR, P.PF_PAIR)))
    g = np.polynomial.Polynomial(E.TIBIA_COEFFS)
    m, I = knee.tibia_mass_kg, knee.tibia_inertia_kg_m2
    pred = []
    for tk, q, v in zip(res.t, res.q, res.v):
        R, p = lk.body_poses(knee.model, q)["tibia"]
        u = float(lk.contact_parameters(knee.model, q)[P.TF_PAIR][1][0])
        r_c = R @ np.array([u, g(u), 0.0])
        n = R @ np.array([-g.deriv()(u), 1.0, 0.0])
        n /= np.linalg.norm(n)
        pts = lk.point_positions(knee.model, q, ["patella_apex", "tuberosity"])
        e = (pts["patella_apex"] - pts["tuberosity"]) / np.linalg.norm(pts["patella_apex"] - pts["tuberosity"])
        F = sum(x.force for x in lk.evaluate_loads(knee.model, q, v, t=float(tk)).elements
                if x.name.startswith("patellar_ligament")) * e
        s = np.cross(r_c, n)[2]
        pred.append((np.cross(pts["tuberosity"] - p, F)[2] - s * (n @ F)) / (I + m * s * s))
    pred = np.array(pred)
    names = lk.coordinate_names(knee.model)
    w = res.v[:, names.index(E.THETA)]
    fd = np.gradient(w, res.t)[1:-1]
    # against the simulated d omega / dt: central differences at 5e-4 s (ringing + the steep rise
    # before the ACL engages) limit this to ~10 %
    assert np.max(np.abs(fd - pred[1:-1])) < 0.10 * np.max(np.abs(pred))
    # against the solver's accelerations at the same instants (the balance series, which uses the
    # contact multiplier that the prediction eliminates): only the neglected velocity terms
    # (omega < 3 rad/s, contact sliding < 0.3 m/s here) remain
    bal = kick.tibial_angular_acceleration_balance_rad_s2[: pred.size]
    assert np.max(np.abs(bal - pred)) < 0.03 * np.max(np.abs(pred)) + 2.0
    # and the reported quadriceps-phase peak is this phase's peak
    assert kick.quadriceps_phase_peak_tibial_angular_acceleration_rad_s2 == pytest.approx(
        np.max(np.abs(kick.tibial_angular_acceleration_rad_s2[kick.t_s < t_eng])))


def test_raw_peak_is_the_acl_catch_not_the_quadriceps(kick):
    """The raw peak comes after the ACL engages, with the ACL taut, and exceeds the quadriceps-phase
    peak; the hinge-equivalent acceleration (quadriceps moment about the contact / (I + m r_c^2))
    stays of the seed's order (not a fit: it uses only the model's own forces and geometry)."""
    k = int(np.argmax(np.abs(kick.tibial_angular_acceleration_rad_s2)))
    assert kick.peak_time_s == kick.t_s[k] > kick.first_ligament_engagement_s
    assert kick.ligament_forces_N["ACL"][k] > 100.0
    assert kick.peak_tibial_angular_acceleration_rad_s2 > 2.0 * kick.quadriceps_phase_peak_tibial_angular_acceleration_rad_s2
    assert 0.03 < np.min(kick.patellar_moment_arm_m) and np.max(kick.patellar_moment_arm_m) < 0.09   # anterior of the contact [m]
    assert 100.0 < kick.quadriceps_phase_peak_hinge_equivalent_rad_s2 < 1000.0
    # the ACL catch is a finite event (dt-converged, ~5 ms wide): a 50 Hz low-pass keeps most of it
    assert 0.3 * kick.peak_tibial_angular_acceleration_rad_s2 < kick.filtered_peak_tibial_angular_acceleration_rad_s2 \
        < kick.peak_tibial_angular_acceleration_rad_s2


def test_kick_forces_vs_seed(kick):
    # seed: patello-femoral above tibio-femoral; here it holds for most of the run (about 70 %)
    share = np.mean(kick.patellofemoral_force_N > kick.tibiofemoral_force_N)
    assert share == pytest.approx(kick.patellofemoral_above_tibiofemoral_share)
    assert share > 0.5


def test_kick_result_is_frozen(kick):
    with pytest.raises(ValueError):
        kick.tibial_angular_acceleration_balance_rad_s2[0] = 0.0
    with pytest.raises(ValueError):
        kick.ligament_forces_N["ACL"][0] = 0.0
    with pytest.raises(TypeError):
        kick.ligament_forces_N["ACL"] = np.zeros(3)        # type: ignore[index]


def test_kick_rejects_bad_input():
    import linkage as lk
    with pytest.raises(lk.ModelError):
        P.kick(amplitude_N=-1.0)


def test_default_kick_with_the_1993_ligaments_vs_seed(kick_1993):
    k = kick_1993
    assert k.converged, k.message
    assert k.ligament_setup == "engin_tumer_1993"
    # the cruciates are taut from the start: no quadriceps-only phase, no sliding before a catch
    assert k.first_ligament_engagement_s == 0.0 and k.quadriceps_phase_peak_tibial_angular_acceleration_rad_s2 is None
    assert 0.0 < k.min_flexion_deg < 15.0                       # seed: 55 -> 5.5 deg within the pulse
    assert k.peak_patellofemoral_force_N > k.peak_tibiofemoral_force_N     # seed: PF above TF
    # seed ~360 rad/s^2; this set gives ~470 at dt 5e-4 (the issue note), against ~1900 all-slack
    assert 300.0 < k.peak_tibial_angular_acceleration_rad_s2 < 700.0
    fd = k.tibial_angular_acceleration_rad_s2[1:-1]
    bal = k.tibial_angular_acceleration_balance_rad_s2[1:-1]
    # the moment balance holds (central differences at 5e-4 s blunt the first millisecond's rise)
    assert np.max(np.abs(fd - bal)) < 0.15 * np.max(np.abs(bal)) and np.corrcoef(fd, bal)[0, 1] > 0.99
    assert np.min(k.tibiofemoral_force_N) > -1e-6 and np.min(k.patellofemoral_force_N) > -1e-6


def test_three_body_knee_rejects_a_quadratic_ligament_set():
    import linkage as lk
    from knee_models import engin_2d as E
    with pytest.raises(lk.ModelError, match="wismans"):
        P.build_three_body_knee(ligaments=E.ENGIN_MOEINZADEH_1983)


def test_cli_kick_json(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "arthrolab", "knee", "kick", "--dt", "5e-4", "--ligaments", "all-slack",
                           "--json"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    for key in ("peak_tibial_angular_acceleration_rad_s2", "peak_tibiofemoral_force_N", "peak_patellofemoral_force_N",
                "quadriceps_phase_peak_tibial_angular_acceleration_rad_s2", "quadriceps_phase_peak_hinge_equivalent_rad_s2"):
        assert doc[key] > 0
    assert doc["first_engaged_ligament"] == "ACL"
