"""Constrained dynamics: energy, agreement and order of the three formulations, inverse
dynamics of the simulated motion, unilateral contact events, classical impact."""
from __future__ import annotations

import numpy as np
import pytest

import linkage as lk
from linkage import mechanisms as M
from linkage.surfaces import PlaneSurface, SphereSurface


def _pendulum_four_bar():
    b = lk.LinkageBuilder.from_linkage(M.four_bar(masses=True))
    b.set_gravity((0.0, -9.81, 0.0))
    return b.build().compile()


CASES = [("ede", "rk4", 1e-3, 1e-7), ("mde", "rk4", 1e-3, 1e-7), ("ede", "adaptive", 2e-2, 1e-9),
         ("mde", "adaptive", 2e-2, 1e-8), ("newmark", "rk4", 1e-3, 2e-3), ("ede", "euler", 2e-4, 2e-2)]


@pytest.mark.parametrize("method,integrator,dt,tol", CASES, ids=[f"{m}-{i}" for m, i, _, _ in CASES])
def test_unforced_four_bar_conserves_energy(method, integrator, dt, tol, backend):
    """Released at rest under gravity, no damping: total energy constant to ``tol`` (relative to
    the swing's kinetic energy) over 0.4 s."""
    model = _pendulum_four_bar()
    q0 = lk.close_loops(model).raise_if_failed().q
    res = lk.simulate(model, q0, None, 0.4, dt, lk.SimulationOptions(method=method, integrator=integrator),
                      backend=backend)
    res.raise_if_failed()
    assert res.backend == ("python" if backend == "python" else "compiled-vm")
    assert res.energy_J is not None
    swing = float(np.max(res.kinetic_J))
    assert swing > 0.05
    assert np.ptp(res.energy_J) <= tol * swing
    assert res.max_closure_residual < (1e-2 if integrator == "euler" else 1e-6)


def test_the_three_formulations_agree_and_converge_at_their_order():
    model = _pendulum_four_bar()
    q0 = lk.close_loops(model).raise_if_failed().q
    ref = lk.simulate(model, q0, None, 0.3, 0.01, lk.SimulationOptions(method="mde", integrator="adaptive",
                                                                       rtol=1e-12, atol=1e-13))
    A_ref = ref.joints()["A"][-1, 0]

    def final_A(method, integrator, dt):
        r = lk.simulate(model, q0, None, 0.3, dt, lk.SimulationOptions(method=method, integrator=integrator))
        return r.joints()["A"][-1, 0]

    for method, integrator, dts, order in (("ede", "rk4", (0.005, 0.0025), 4), ("mde", "rk4", (0.01, 0.005), 4),
                                          ("newmark", "rk4", (0.004, 0.002), 2), ("ede", "euler", (0.002, 0.001), 1)):
        e1, e2 = (abs(final_A(method, integrator, dt) - A_ref) for dt in dts)
        observed = np.log2(e1 / e2)
        assert abs(observed - order) < 0.6, (method, integrator, observed)
    assert abs(final_A("newmark", "rk4", 0.001) - A_ref) < 3e-5        # second order: 1.4e-5 rad at 1 ms
    # semi-implicit (symplectic) Euler: first order too, but without the explicit update's secular
    # energy gain (mean energy of the second second minus the first, over the swing's kinetic energy)
    for method in ("ede", "mde"):
        e1, e2 = (abs(final_A(method, "semi_implicit_euler", dt) - A_ref) for dt in (0.002, 0.001))
        assert abs(np.log2(e1 / e2) - 1.0) < 0.6, (method, np.log2(e1 / e2))
    drift = {}
    for integrator in ("euler", "semi_implicit_euler"):
        r = lk.simulate(model, q0, None, 2.0, 2e-3, lk.SimulationOptions(method="mde", integrator=integrator))
        n = len(r.energy_J)
        drift[integrator] = float((np.mean(r.energy_J[n // 2:]) - np.mean(r.energy_J[:n // 2])) / np.max(r.kinetic_J))
    assert drift["euler"] > 0.02 and abs(drift["semi_implicit_euler"]) < 0.5 * drift["euler"], drift
    assert abs(final_A("mde", "rk4", 0.005) - final_A("ede", "rk4", 0.005)) < 1e-6


def test_inverse_dynamics_of_the_simulated_motion_reproduces_the_applied_torque(backend):
    b = lk.LinkageBuilder.from_linkage(M.four_bar(masses=True))
    b.set_gravity((0.0, -9.81, 0.0))
    wave = lk.HalfSinePulse(amplitude=0.8, duration=0.2)
    b.add_element(lk.TimeJointForce("drive", "A", wave))
    model = b.build().compile()
    q0 = lk.close_loops(model).raise_if_failed().q
    res = lk.simulate(model, q0, None, 0.2, 1e-3, lk.SimulationOptions(method="ede", integrator="rk4"),
                      backend=backend)
    free = lk.LinkageBuilder.from_linkage(model.linkage)
    free_model = lk.LinkageBuilder.from_linkage(M.four_bar(masses=True))
    free_model.set_gravity((0.0, -9.81, 0.0))
    passive = free_model.build().compile()          # same linkage without the drive
    del free
    for k in (40, 100, 160):
        q, v = res.q[k], res.v[k]
        a = (res.v[k + 1] - res.v[k - 1]) / (res.t[k + 1] - res.t[k - 1])
        Mq = lk.mass_matrix(passive, q)
        b_, _ = passive.tree.rnea(q, v, np.zeros(passive.nv), [])
        Q = lk.evaluate_loads(passive, q, v, gravity=False).Q
        rhs = Mq @ a + b_ - Q                       # = Phi_q^T lambda + D^T tau
        J = lk.constraint_jacobian(passive, q)
        D = lk.joint_variable_rows(passive, q, ["A"])[1]
        x = np.linalg.lstsq(np.hstack([J.T, D.T]), rhs, rcond=None)[0]
        assert x[-1] == pytest.approx(wave(res.t[k]), abs=2e-4)


def _hopper(unilateral=True):
    """A 2 kg body on a vertical slide whose spherical foot rests on the ground plane."""
    b = lk.LinkageBuilder("hopper")
    b.add_body("g", ground=True)
    b.add_body("body", mass=2.0, inertia=[0.01, 0.01, 0.01])
    b.add_joint("slide", "prismatic", "g", "body", origin=(0, 0.05, 0), axis=(0, 1, 0))
    b.add_point("top", "body", (0.0, 0.05, 0.0), coordinates="global")
    b.add_higher_pair("foot", "body", SphereSurface(0.05, cap=-1), "g", PlaneSurface(),
                      frame1=lk.Pose(np.eye(3), np.zeros(3)))
    b.set_gravity((0.0, -9.81, 0.0))
    return b


def test_contact_opens_and_closes_at_the_ballistic_times(backend):
    """Half-sine lift F0 sin(pi t / tau): the foot leaves when F = m g, at
    t_r = tau/pi asin(m g / F0); it lands again at the ballistic time (closed form below)."""
    m_, g, F0, tau = 2.0, 9.81, 60.0, 0.1
    b = _hopper()
    b.add_element(lk.TimeForce("lift", "top", lk.HalfSinePulse(F0, tau), (0.0, 1.0, 0.0)))
    model = b.build().compile()
    q0 = lk.close_loops(model).raise_if_failed().q
    resting = _hopper().build().compile()
    rest = lk.static_forces(resting, lk.close_loops(resting).q)
    assert rest.contacts["foot"].normal == pytest.approx(m_ * g)          # compressive, carries the weight
    dt = 1e-3
    res = lk.simulate(model, q0, None, 0.4, dt, lk.SimulationOptions(method="ede", integrator="rk4",
                                                                       unilateral=["foot"]), backend=backend)
    res.raise_if_failed()
    w = np.pi / tau
    t_r = np.arcsin(m_ * g / F0) / w
    v_end = F0 / m_ / w * (np.cos(w * t_r) - np.cos(w * tau)) - g * (tau - t_r)
    y_end = (F0 / m_ / w * (np.cos(w * t_r) * (tau - t_r) - (np.sin(w * tau) - np.sin(w * t_r)) / w)
             - 0.5 * g * (tau - t_r) ** 2)
    t_land = tau + (v_end + np.sqrt(v_end ** 2 + 2 * g * y_end)) / g
    assert [(e.kind, e.pair) for e in res.events] == [("release", "foot"), ("engage", "foot")]
    assert res.events[0].t == pytest.approx(t_r, abs=1e-5)
    assert res.events[1].t == pytest.approx(t_land, abs=1e-5)
    after = res.t > t_land + 0.01
    np.testing.assert_allclose(res.contact_forces["foot"][after], m_ * g, rtol=1e-6)   # plastic landing, at rest
    flight = (res.t > t_r + 0.002) & (res.t < t_land - 0.002)
    assert np.all(res.contact_forces["foot"][flight] == 0.0)


def test_classical_impact_of_a_planar_body_against_a_hand_solution():
    """A free planar body (mass m, inertia I) touches a plane at C; impulse P at A. With e = 0:
    Lambda from n . (dv_G + dw x r_C) = 0, dv_G = (P + Lambda n) / m, dw = (r_A x P + r_C x Lambda n) / I."""
    m_, I = 3.0, 0.05
    b = lk.LinkageBuilder("block")
    b.add_body("g", ground=True)
    b.add_body("block", mass=m_, inertia=[1.0, 1.0, I])
    b.add_joint("plane", "planar", "g", "block", origin=(0, 0.1, 0), axis=(0, 0, 1))
    b.add_point("A", "block", (0.12, 0.15, 0.0), coordinates="global")
    b.add_higher_pair("floor", "block", SphereSurface(0.02, cap=-1), "g", PlaneSurface(),
                      frame1=lk.Pose(np.eye(3), np.array([-0.05, -0.08, 0.0])), params2=(-0.05, 0.0))
    model = b.build().compile()
    q = lk.close_loops(model).raise_if_failed().q
    P = np.array([1.0, -2.0, 0.0])
    res = lk.impact(model, q, np.zeros(model.nv), [lk.Impulse("A", tuple(P))])
    G = lk.body_poses(model, q)["block"][1]          # the body frame origin is its centre of mass
    R_b = lk.body_poses(model, q)["block"][0]
    C = G + R_b @ np.array([-0.05, -0.08, 0.0]) + np.array([0.0, -0.02, 0.0])   # lowest point of the foot
    A = lk.point_positions(model, q)["A"]
    rC, rA, n = C - G, A - G, np.array([0.0, 1.0, 0.0])
    cross_z = lambda u, w: u[0] * w[1] - u[1] * w[0]  # noqa: E731
    # n . dv_C = n.(P + L n)/m + (rA x P + rC x L n)_z / I * (e_z x rC) . n = 0
    ez_x_rC = np.array([-rC[1], rC[0], 0.0])
    L = -(n @ P / m_ + cross_z(rA, P) / I * (ez_x_rC @ n)) / (1.0 / m_ + cross_z(rC, n) / I * (ez_x_rC @ n))
    assert res.contact_impulses["floor"] == pytest.approx(L, rel=1e-9)
    dvG = (P + L * n) / m_
    dw = (cross_z(rA, P) + cross_z(rC, L * n)) / I
    v_plus = res.v_plus
    pose_dot = model.tree.frame_jacobians(q, [model.body_frames["block"]])[2][0] @ v_plus
    np.testing.assert_allclose(pose_dot[:2], dvG[:2], atol=1e-12)
    assert pose_dot[5] == pytest.approx(dw, rel=1e-9)
    assert res.residual < 1e-12


def test_impact_restitution_reverses_the_approach_velocity():
    model = _hopper().build().compile()
    q = lk.close_loops(model).raise_if_failed().q
    v_minus = np.zeros(model.nv)
    rec = model.record("slide")
    v_minus[rec.idx_v] = -1.5          # falling onto the floor (constraint momentarily violated)
    res = lk.impact(model, q, v_minus, restitution=0.6, restitution_pairs=["foot"])
    assert res.v_plus[rec.idx_v] == pytest.approx(0.9, rel=1e-9)
    assert res.contact_impulses["foot"] == pytest.approx(2.0 * 2.4, rel=1e-9)


def test_bad_simulation_input():
    model = _pendulum_four_bar()
    q0 = lk.close_loops(model).q
    with pytest.raises(lk.ModelError, match="unknown method 'rk5'"):
        lk.simulate(model, q0, None, 0.1, 1e-3, lk.SimulationOptions(method="rk5"))
    with pytest.raises(lk.ModelError, match="unknown integrator"):
        lk.simulate(model, q0, None, 0.1, 1e-3, lk.SimulationOptions(integrator="leapfrog"))
    with pytest.raises(lk.ModelError, match="positive"):
        lk.simulate(model, q0, None, -1.0, 1e-3)
    with pytest.raises(lk.ModelError, match="unknown independent"):
        lk.simulate(model, q0, None, 0.1, 1e-3, lk.SimulationOptions(method="mde", independent=["Z"]))
    res = lk.simulate(model, q0, None, 0.05, 1e-3, lk.SimulationOptions(method="mde", independent=["A"]))
    assert res.converged


def test_a_free_motion_without_mass_is_reported_not_raised(backend):
    b = lk.LinkageBuilder("massless")
    b.add_body("g", ground=True)
    b.add_body("link")
    b.add_joint("R", "revolute", "g", "link", origin=(0, 0, 0), axis=(0, 0, 1))
    model = b.build().compile()
    res = lk.simulate(model, model.design_q, None, 0.01, 1e-3, backend=backend)
    assert res.status is lk.SolverStatus.SINGULAR_JACOBIAN and "carries no mass" in res.message
    with pytest.raises(lk.ConvergenceError, match="carries no mass"):
        res.raise_if_failed()


def _puck_on_dome(phi0_rad):
    """A 1 kg puck (sphere r) at rest on a fixed dome (sphere R), phi0 from the top; frictionless,
    so it slides like a particle on a circle of radius R + r."""
    R, r = 0.3, 0.02
    b = lk.LinkageBuilder("puck_on_dome")
    b.add_body("g", ground=True)
    b.add_body("puck", mass=1.0, inertia=[1e-4, 1e-4, 1e-4])
    b.add_joint("plane", "planar", "g", "puck", frame1=lk.Pose.identity(), frame2=lk.Pose.identity())
    s1, s2 = (-r * np.sin(phi0_rad), 0.0), (R * np.sin(phi0_rad), 0.0)
    b.add_higher_pair("dome", "puck", SphereSurface(r, cap=-1), "g", SphereSurface(R, cap=1), params1=s1, params2=s2)
    b.set_gravity((0.0, -9.81, 0.0))
    model = b.build().compile()
    p = (R + r) * np.array([np.sin(phi0_rad), np.cos(phi0_rad), 0.0])
    q = lk.configuration_from_body_poses(model, {"puck": (np.eye(3), p)}, {"dome": np.array([*s1, *s2])})
    return model, lk.close_loops(model, q).raise_if_failed().q


def _release_angle(model, res):
    k = int(np.searchsorted(res.t, res.events[0].t))
    p = lk.body_poses(model, res.q[k])["puck"][1]
    return float(np.arctan2(p[0], p[1]))


def test_contact_event_hysteresis_release_angle_and_no_chatter():
    """Puck sliding off a dome from rest at phi0: N = m g (3 cos(phi) - 2 cos(phi0)), so it leaves at
    cos(phi) = 2/3 cos(phi0); with the release band F_h it leaves where N = -F_h. A first-order
    integrator's position error (~ dt^2 g / 2 = 5 um here) pushes the freshly released puck back into
    the dome: without a penetration band semi-implicit Euler chatters open/closed; a band above that
    error leaves one release."""
    phi0, g, t_end = np.radians(25.0), 9.81, 0.3
    model, q0 = _puck_on_dome(phi0)
    base = dict(unilateral=["dome"])
    res = lk.simulate(model, q0, None, t_end, 1e-3, lk.SimulationOptions(method="mde", integrator="rk4", **base))
    assert res.converged and [e.kind for e in res.events] == ["release"]
    assert _release_angle(model, res) == pytest.approx(np.arccos(2.0 / 3.0 * np.cos(phi0)), abs=2e-4)
    F_h = 0.5
    res = lk.simulate(model, q0, None, t_end, 1e-3,
                      lk.SimulationOptions(method="mde", integrator="rk4", release_force=F_h, **base))
    assert _release_angle(model, res) == pytest.approx(np.arccos((2.0 * np.cos(phi0) - F_h / g) / 3.0), abs=2e-4)
    plain = lk.simulate(model, q0, None, t_end, 1e-3, lk.SimulationOptions(method="mde", integrator="semi_implicit_euler",
                                                                             **base))
    assert len(plain.events) > 10, [e.kind for e in plain.events]
    for method, integrator in (("mde", "semi_implicit_euler"), ("newmark", "rk4")):
        band = lk.simulate(model, q0, None, t_end, 1e-3, lk.SimulationOptions(method=method, integrator=integrator,
                                                                                engage_penetration=2e-5, **base))
        assert band.converged and [e.kind for e in band.events] == ["release"], method
        assert _release_angle(model, band) == pytest.approx(np.arccos(2.0 / 3.0 * np.cos(phi0)), abs=2e-3)
    with pytest.raises(lk.ModelError, match="release_force"):
        lk.simulate(model, q0, None, 0.1, 1e-3, lk.SimulationOptions(release_force=-1.0))
    with pytest.raises(lk.ModelError, match="engage_penetration"):
        lk.simulate(model, q0, None, 0.1, 1e-3, lk.SimulationOptions(engage_penetration=float("nan")))


def test_unilateral_impact_releases_a_pulling_contact():
    """Hopper resting on the floor: an upward impulse makes the bilateral contact impulse tensile
    (-P, the floor holding the body down); unilateral, the contact opens, carries nothing, and the
    body leaves with P / m. A downward impulse is the same both ways (compressive)."""
    model = _hopper().build().compile()
    q = lk.close_loops(model).raise_if_failed().q
    rec = model.record("slide")
    up = [lk.Impulse("top", (0.0, 3.0, 0.0))]
    bil = lk.impact(model, q, np.zeros(model.nv), up)
    assert bil.contact_impulses["foot"] == pytest.approx(-3.0, rel=1e-9) and bil.released == ()
    uni = lk.impact(model, q, np.zeros(model.nv), up, unilateral=["foot"])
    assert uni.released == ("foot",) and uni.contact_impulses["foot"] == 0.0
    assert uni.v_plus[rec.idx_v] == pytest.approx(3.0 / 2.0, rel=1e-9)
    down = [lk.Impulse("top", (0.0, -3.0, 0.0))]
    a = lk.impact(model, q, np.zeros(model.nv), down)
    b = lk.impact(model, q, np.zeros(model.nv), down, unilateral=["foot"])
    assert b.released == () and a.contact_impulses["foot"] > 0
    assert b.contact_impulses["foot"] == pytest.approx(a.contact_impulses["foot"], rel=1e-12)
    with pytest.raises(lk.ModelError, match="unknown higher pair"):
        lk.impact(model, q, np.zeros(model.nv), down, unilateral=["knee"])
