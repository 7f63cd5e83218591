"""The 3D knee (seed 002 / seed 000 section 3.2): joint coordinates, frame alignment, and the
physics checks of issue 15 (gravity equilibrium, planar symmetry against a 2D run, varus opening
and closing, medial against lateral force, energy balance)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import linkage as lk
from knee_models import knee_3d as k3


def _printed_eq_2_3(alpha: float, beta: float, gamma: float) -> np.ndarray:
    """Seed 002 eq 2.3 exactly as printed (entry (1, 2) misprinted)."""
    sa, ca, sb, cb, sg, cg = (math.sin(alpha), math.cos(alpha), math.sin(beta), math.cos(beta), math.sin(gamma),
                              math.cos(gamma))
    return np.array([[sb * cg, sb * cg, cb],
                     [-ca * sg - sa * cb * cg, ca * cg - sa * cb * sg, sa * sb],
                     [sa * sg - ca * cb * cg, -sa * cg - ca * cb * sg, ca * sb]])


# ---------------------------------------------------------------------- Grood-Suntay coordinates
def test_seed002_eq_2_3_rederived_matches_the_print_except_the_misprinted_entry():
    rng = np.random.default_rng(3)
    for _ in range(20):
        a, g = rng.uniform(-1.5, 1.5, 2)
        b = 0.5 * math.pi + rng.uniform(-0.5, 0.5)
        R = k3.seed002_rotation_matrix(a, b, g)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        diff = np.abs(R - _printed_eq_2_3(a, b, g))
        diff[0, 1] = 0.0
        assert np.max(diff) < 1e-14
        assert R[0, 1] == pytest.approx(math.sin(b) * math.sin(g), abs=1e-14)
    P = _printed_eq_2_3(0.4, 1.2, 0.7)
    assert np.linalg.norm(P @ P.T - np.eye(3)) > 0.1          # the print is not a rotation


def test_seed002_convention_is_the_right_knee_case_of_ours():
    # seed 002 axes (right knee): x lateral = -Y, y anterior = X, z proximal = Z of ours
    P = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    rng = np.random.default_rng(4)
    for _ in range(10):
        a, abd, g = rng.uniform(-1.0, 1.0, 3)
        np.testing.assert_allclose(P @ k3.seed002_rotation_matrix(a, 0.5 * math.pi + abd, g) @ P.T,
                                   k3.jcs_rotation(a, -abd, g, "right"), atol=1e-14)


@pytest.mark.parametrize("side", ["left", "right"])
def test_jcs_conversions_both_ways(side):
    rng = np.random.default_rng(5)
    for _ in range(20):
        c = k3.JcsCoordinates(*rng.uniform(-1.2, 1.2, 3), *rng.uniform(-0.05, 0.05, 3))
        R, p = k3.pose_from_jcs(c, side)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(k3.jcs_from_pose(R, p, side).as_array(), c.as_array(), atol=1e-12)


def test_jcs_senses_are_clinical():
    s = 0.2
    for side, lateral in (("left", 1.0), ("right", -1.0)):
        distal = np.array([0.0, 0.0, -1.0])
        assert (k3.jcs_rotation(s, 0, 0, side) @ distal)[0] < 0               # flexion: distal tibia posterior
        assert (k3.jcs_rotation(0, s, 0, side) @ distal)[1] * lateral < 0     # adduction: distal tibia medial
        assert (k3.jcs_rotation(0, 0, s, side) @ np.array([1.0, 0, 0]))[1] * lateral > 0  # external: toes lateral
    with pytest.raises(lk.ModelError, match="side"):
        k3.jcs_rotation(0, 0, 0, "middle")
    with pytest.raises(lk.SingularConfigurationError, match="parallel to the flexion axis"):
        k3.jcs_from_pose(k3.jcs_rotation(0.0, 0.5 * math.pi, 0.0), np.zeros(3))


# ---------------------------------------------------------------------- data and frame alignment
@pytest.fixture(scope="module")
def geometry():
    return k3.seed002_geometry()


@pytest.fixture(scope="module")
def knee():
    return k3.build_knee_3d()


def test_alignment_puts_seed002_contacts_on_seed004_contact_and_profile(geometry):
    al = geometry.alignment
    assert al.contact_mismatch < 1e-12
    # seed 004's femoral profile lies within 1.5 mm rms of the aligned sphere sections (x -45..-10 mm)
    assert al.profile_rms < 1.5e-3
    assert al.best_fit_centre_offset < 2.0e-3
    assert abs(al.plateau_height_mismatch) < 1.0e-3
    sep = np.linalg.norm(al.contacts_F["medial"] - al.contacts_F["lateral"])
    assert sep == pytest.approx(0.0205, abs=1e-3)               # ridge reading: on the eminence flanks
    assert al.contacts_F["medial"][1] < 0 < al.contacts_F["lateral"][1]
    valley = k3.seed002_geometry("valley").alignment
    assert np.linalg.norm(valley.contacts_F["medial"] - valley.contacts_F["lateral"]) == pytest.approx(0.0475, abs=1e-3)


def test_table5_strains_at_full_extension_in_the_assembled_model(knee):
    """Seed 004 Tables 4-5: the bundle lengths at full extension give the Table 5 strains
    (knee_parameters.md 1.3: the tibial offset fits the slack lengths to 0.003 mm rms)."""
    q = knee.q_full_extension
    assert np.max(np.abs(lk.constraint_residual(knee.model, q))) < 1e-12
    lengths = {e.name: e.length for e in lk.evaluate_loads(knee.model, q).elements if e.kind == "ligament"}
    for b in knee.config.ligaments:
        assert lengths[b.name] / b.slack_length_m - 1.0 == pytest.approx(b.reference_strain, abs=3e-4)


def test_lenhart_strands_keep_their_zero_pose_strains_at_full_extension():
    al = k3.lenhart_alignment()
    assert al.rms < 7e-3 and 0.95 < al.scale < 1.05
    assert np.linalg.det(al.axis_map) == pytest.approx(-1.0)    # the right knee mirrored into a left knee
    knee = k3.build_knee_3d(k3.Knee3DConfig(ligament_set="lenhart2015"))
    lengths = {e.name: e.length for e in lk.evaluate_loads(knee.model, knee.q_full_extension).elements
               if e.kind == "ligament"}
    assert len(lengths) == 55
    for b in knee.config.ligaments:
        assert lengths[b.name] / b.slack_length_m - 1.0 == pytest.approx(b.reference_strain, abs=1.5e-3)


def test_bad_inputs_are_refused():
    with pytest.raises(lk.ModelError, match="unknown ligament set"):
        k3.ligament_bundles("crowninshield")
    with pytest.raises(lk.ModelError, match="unknown coordinates"):
        k3.build_knee_3d(k3.Knee3DConfig(coordinates="quaternion"))
    with pytest.raises(lk.ModelError, match="unknown reading"):
        k3.seed002_geometry("flat")
    with pytest.raises(lk.ModelError, match="amplitude"):
        k3.Pulse("anterior", -5.0)
    with pytest.raises(lk.ModelError, match="unknown load kind"):
        k3.Pulse("sideways")
    with pytest.raises(lk.ModelError, match="shape"):
        k3.Pulse("varus", 10.0, 0.05, "triangle")


# ---------------------------------------------------------------------- checks
def test_static_equilibrium_under_gravity_near_full_extension(knee):
    st = k3.static_equilibrium(knee)
    assert st.converged and st.stability == "stable"
    assert st.residual < 1e-5 and st.body_residual < 1e-8
    assert not st.open and all(f > 0 for f in st.contact_force_N.values())
    # the leg (39.2 N) hangs on its ligaments: their pull up the tibia exceeds the weight by the contact load
    assert 0.0 < math.degrees(st.jcs.flexion) < 10.0


def test_symmetric_knee_stays_planar_and_agrees_with_its_2d_projection():
    c = k3.planar_symmetry_check(dt_s=1e-3, t_end_s=0.06)
    assert c.status_3d is lk.SolverStatus.CONVERGED and c.status_2d is lk.SolverStatus.CONVERGED
    assert max(c.max_out_of_plane) < 1e-9
    assert c.max_flexion_dev_deg < 1e-3 and c.max_translation_dev_mm < 1e-3
    assert c.max_contact_force_dev_N < 1e-3 * c.peak_contact_force_N


def test_chain_parametrisation_does_not_change_the_motion():
    pulse = k3.Pulse("posterior", 80.0, 0.02)
    runs = {}
    for coords in k3.COORDINATES:
        knee = k3.build_knee_3d(k3.Knee3DConfig(coordinates=coords), pulse=pulse)
        res = lk.simulate(knee.model, knee.q_full_extension, None, 0.03, 1e-3, k3.simulation_options_3d("ede", "rk4"))
        runs[coords] = (knee, res)
    (ka, ra), (kb, rb) = runs.values()
    for qa, qb in zip(ra.q, rb.q):
        Ra, pa = ka.tibia_pose(qa)
        Rb, pb = kb.tibia_pose(qb)
        assert np.max(np.abs(Ra - Rb)) < 1e-6 and np.max(np.abs(pa - pb)) < 1e-7


def test_varus_moment_opens_the_lateral_compartment_and_it_closes_again():
    """With the valley reading of seed 002's planes (the ridge reading opens the medial side first
    in this test: knee_models/docs/knee_3d.md)."""
    pulse = k3.Pulse("varus", 25.0, 0.04, shape="exp-sine")
    cfg = k3.Knee3DConfig(geometry=k3.seed002_geometry("valley"))
    r = k3.pulse_response_3d(cfg, pulse=pulse, method="mde", dt_s=1e-3, t_end_s=0.1)
    assert r.converged
    lateral = r.open_intervals["lateral"]
    assert not r.open_intervals["medial"] and len(lateral) >= 1
    t_open, t_close = lateral[0].t_open_s, lateral[0].t_close_s
    assert 0.0 < t_open < 0.04 and t_close is not None and t_open < t_close < 0.1
    # located inside a step: the bilateral run's lateral force crosses zero at the same time
    knee = k3.build_knee_3d(cfg, pulse=pulse)
    bil = lk.simulate(knee.model, k3.start_configuration(knee), None, t_open + 0.003, 1e-3,
                      lk.SimulationOptions(method="mde", integrator="rk4"))
    f = bil.contact_forces["lateral"]
    k = int(np.nonzero(f < 0)[0][0])
    t_cross = bil.t[k - 1] + (bil.t[k] - bil.t[k - 1]) * f[k - 1] / (f[k - 1] - f[k])
    assert t_open == pytest.approx(t_cross, abs=2e-5)
    assert r.contact_force_N["medial"].max() > r.contact_force_N["lateral"].max()


def test_medial_force_exceeds_lateral_in_a_varus_loaded_stance(knee):
    """2.5 body weights of compression through the condyle centres with a 3 % BW x height
    adduction moment (70 kg, 1.75 m) at 15 degrees of flexion: the medial compartment carries
    the load, and the compression steadies the knee (adduction below 10 degrees)."""
    R = k3.jcs_rotation(math.radians(15.0), 0.0, 0.0)
    bw = 70.0 * 9.81
    loads = (lk.PointForce("stance", "jcs_centre", 2.5 * bw, direction=tuple(R[:, 2])),
             k3.moment_load(knee, "varus", 0.03 * bw * 1.75))
    st = k3.static_equilibrium(knee, flexion_deg=15.0, loads=loads, gravity=False)
    assert st.converged and st.body_residual < 1e-6
    assert st.contact_force_N["medial"] > 2.0 * st.contact_force_N["lateral"] >= 0.0
    assert 0.0 < math.degrees(st.jcs.adduction) < 10.0


def test_energy_balance_with_ligaments_and_contact():
    # a smooth pulse (the trapezoidal work is then second order) that keeps both contacts closed
    r = k3.pulse_response_3d(pulse=k3.Pulse("anterior", 150.0, 0.03, shape="exp-sine"), method="ede", dt_s=1e-3,
                             t_end_s=0.05)
    assert r.converged and not r.events
    work = float(np.max(np.abs(r.external_work_J)))
    assert work > 0.1
    assert float(np.max(np.abs(r.energy_balance_J))) < 2e-3 * work


def test_general_explicit_surfaces_give_the_same_knee():
    """Engin's general form: the plateaus as explicit polynomial surfaces y' = g(x', z') (the same
    planes, written in frames aligned with the tibia) give the same motion as seed 002's planes."""
    g = k3.seed002_geometry()
    plateaus = {}
    for side, p in g.plateaus.items():
        n = p.frame.rotation[:, 1]                       # plane normal, tibial axes
        R = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])   # frame y = tibial Z
        nl = R.T @ n                                     # normal in that frame: y = -(nx x + nz z) / ny
        poly = lk.PolynomialSurface({(1, 0): -nl[0] / nl[1], (0, 1): -nl[2] / nl[1]})
        plateaus[side] = k3.ContactSurface(poly, lk.Pose(R, p.frame.translation), (0.0, 0.0))
    general = k3.Knee3DGeometry(g.condyles, plateaus, g.tibial_origin_F, g.jcs_centre_F, None, "polynomial_plateaus")
    pulse = k3.Pulse("posterior", 80.0, 0.02)
    runs = []
    for geo in (g, general):
        knee = k3.build_knee_3d(k3.Knee3DConfig(geometry=geo), pulse=pulse)
        res = lk.simulate(knee.model, knee.q_full_extension, None, 0.03, 1e-3, k3.simulation_options_3d("ede", "rk4"))
        assert res.converged
        runs.append((knee, res))
    (ka, ra), (kb, rb) = runs
    for qa, qb in zip(ra.q, rb.q):
        Ra, pa = ka.tibia_pose(qa)
        Rb, pb = kb.tibia_pose(qb)
        assert np.max(np.abs(Ra - Rb)) < 1e-8 and np.max(np.abs(pa - pb)) < 1e-9


def test_compiled_and_python_backends_agree_through_contact_events():
    """The varus run (the lateral compartment opens and closes again) on both backends: the same
    events within 1e-9 s, the same motion and contact forces (issue 11's agreement rule)."""
    pulse = k3.Pulse("varus", 25.0, 0.04, shape="exp-sine")
    cfg = k3.Knee3DConfig(geometry=k3.seed002_geometry("valley"))
    runs = {be: k3.pulse_response_3d(cfg, pulse=pulse, method="mde", dt_s=1e-3, t_end_s=0.1, backend=be)
            for be in ("python", "compiled")}
    py, co = runs["python"], runs["compiled"]
    assert py.backend == "python" and co.backend.startswith("compiled") and co.backend_message == ""
    assert py.converged and co.converged and len(py.events) == len(co.events) >= 2
    for a, b in zip(py.events, co.events):
        assert (a.pair, a.kind) == (b.pair, b.kind) and abs(a.t - b.t) < 1e-9
    assert np.max(np.abs(py.q - co.q)) < 1e-9   # measured 1.3e-10 (m and rad) over 100 steps
    # forces are stiffness times stretch: the ligaments' ~1e6 N/m turn the state difference into
    # ~1e-8 relative (measured 1.2e-8 on the ACL, 1.3e-8 on the lateral contact)
    series = [(py.contact_force_N[c], co.contact_force_N[c]) for c in k3.CONDYLES]
    series += [(py.ligament_force_N[g], co.ligament_force_N[g]) for g in py.ligament_force_N]
    for f, g in series:
        assert np.max(np.abs(f - g)) < 1e-7 * max(1.0, float(np.max(np.abs(f))))
