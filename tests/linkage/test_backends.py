"""The compiled backend against the Python backend on the same analyses: simulate (every method
and integrator, elements and time loads, contact events), closure, sweeps, equilibrium and modes
agree to 1e-10 relative and events to 1e-9 s; what ran and what it cost are on the results; a
model the tracer does not cover falls back with a message; generated C lives in its cache."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import linkage as lk
from linkage import mechanisms as M
from linkage.compiled_fns.backend import BackendWarning
from linkage.compiled_fns.codegen import compile_function, find_compiler
from linkage.surfaces import PlaneSurface, SphereSurface


def _rel(a, b):
    """max |a - b| relative to max(1, max |b|)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b))) / max(1.0, float(np.max(np.abs(b)))) if b.size else 0.0


def _loaded_four_bar() -> lk.Model:
    """The four-bar under gravity with a joint spring, a point damper, a ligament and a time
    torque on the crank: every term of the equations of motion is exercised."""
    b = lk.LinkageBuilder.from_linkage(M.four_bar(masses=True))
    b.set_gravity((0.0, -9.81, 0.0))
    b.add_element(lk.JointSpring("KD", "D", (3.0,), (-1.5,)))
    b.add_point("g_pt", "ground", (0.2, 0.4, 0.0), coordinates="global")
    b.add_point("c_pt", "coupler", (0.25, 0.3, 0.0), coordinates="global")
    b.add_element(lk.PointDamper("damper", "g_pt", "c_pt", 0.4))
    b.add_element(lk.Ligament("band", "g_pt", "c_pt", lk.ParabolicLinearLaw(400.0, 0.105)))
    b.add_element(lk.TimeJointForce("drive", "A", lk.HalfSinePulse(0.6, 0.08)))
    return b.build().compile()


SIM_CASES = [("ede", "euler"), ("ede", "semi_implicit_euler"), ("ede", "rk4"), ("mde", "euler"),
             ("mde", "semi_implicit_euler"), ("mde", "rk4"), ("newmark", "rk4"), ("ede", "adaptive")]


@pytest.fixture(scope="module")
def loaded_four_bar():
    model = _loaded_four_bar()
    return model, lk.close_loops(model, backend="python").raise_if_failed().q


@pytest.mark.parametrize("method,integrator", SIM_CASES, ids=[f"{m}-{i}" for m, i in SIM_CASES])
def test_simulations_agree_on_both_backends(method, integrator, loaded_four_bar):
    model, q0 = loaded_four_bar
    dt = 2e-2 if integrator == "adaptive" else 2e-3
    opts = lk.SimulationOptions(method=method, integrator=integrator, newton_tol=1e-12,
                                baumgarte=(5.0, 5.0) if method == "ede" else None)
    py = lk.simulate(model, q0, None, 0.1, dt, opts, backend="python").raise_if_failed()
    cp = lk.simulate(model, q0, None, 0.1, dt, opts, backend="compiled").raise_if_failed()
    assert (py.backend, cp.backend) == ("python", "compiled-vm")
    assert cp.t.shape == py.t.shape
    # the adaptive integrator's step control reacts to round-off: agreement to its own tolerance
    tol = 1e-8 if integrator == "adaptive" else 1e-10
    for a, b in ((cp.q, py.q), (cp.v, py.v), (cp.kinetic_J, py.kinetic_J), (cp.potential_J, py.potential_J),
                 (cp.element_forces["band"], py.element_forces["band"]),
                 (cp.element_lengths["damper"], py.element_lengths["damper"])):
        assert _rel(a, b) < tol
    assert np.max(np.abs(cp.closure_residual - py.closure_residual)) < 1e-12
    assert np.max(py.element_forces["band"]) > 0.0              # the ligament worked in this run


def _hopper(lift: float = 60.0) -> lk.Model:
    b = lk.LinkageBuilder("hopper")
    b.add_body("g", ground=True)
    b.add_body("body", mass=2.0, inertia=[0.01, 0.01, 0.01])
    b.add_joint("slide", "prismatic", "g", "body", origin=(0, 0.05, 0), axis=(0, 1, 0))
    b.add_point("top", "body", (0.0, 0.05, 0.0), coordinates="global")
    b.add_higher_pair("foot", "body", SphereSurface(0.05, cap=-1), "g", PlaneSurface(),
                      frame1=lk.Pose(np.eye(3), np.zeros(3)))
    b.add_element(lk.TimeForce("lift", "top", lk.HalfSinePulse(lift, 0.1), (0.0, 1.0, 0.0)))
    b.set_gravity((0.0, -9.81, 0.0))
    return b.build().compile()


@pytest.mark.parametrize("method,integrator", [("ede", "rk4"), ("mde", "rk4"), ("newmark", "rk4")])
def test_contact_events_agree_on_both_backends(method, integrator):
    """The hopper leaves the ground and lands again: the same events within 1e-9 s, the same
    motion and contact force."""
    model = _hopper()
    q0 = lk.close_loops(model, backend="python").raise_if_failed().q
    opts = lk.SimulationOptions(method=method, integrator=integrator, unilateral=["foot"], newton_tol=1e-12)
    py = lk.simulate(model, q0, None, 0.4, 2e-3, opts, backend="python").raise_if_failed()
    cp = lk.simulate(model, q0, None, 0.4, 2e-3, opts, backend="compiled").raise_if_failed()
    assert [(e.kind, e.pair) for e in cp.events] == [(e.kind, e.pair) for e in py.events] == \
        [("release", "foot"), ("engage", "foot")]
    assert max(abs(a.t - b.t) for a, b in zip(cp.events, py.events)) < 1e-9
    assert _rel(cp.q, py.q) < 1e-10
    assert _rel(cp.contact_forces["foot"], py.contact_forces["foot"]) < 1e-10


def test_closure_and_sweeps_agree_on_both_backends():
    fb = M.four_bar().compile()
    cranks = np.linspace(0.6, 0.6 + 2 * np.pi, 37)
    sw = {be: lk.sweep(fb, "A", cranks, backend=be).raise_if_failed() for be in ("python", "compiled")}
    assert sw["compiled"].backend == "compiled-vm"
    assert _rel(sw["compiled"].q, sw["python"].q) < 1e-10
    knee = M.knee_topology_linkage().compile()
    rng = np.random.default_rng(5)
    q_near = knee.integrate(knee.design_q, 1e-3 * rng.standard_normal(knee.nv))
    cl = {be: lk.close_loops(knee, q_near, backend=be).raise_if_failed() for be in ("python", "compiled")}
    assert _rel(cl["compiled"].q, cl["python"].q) < 1e-10
    assert cl["compiled"].residual_norm < 1e-10
    slack = lk.LinkageBuilder.from_linkage(knee.linkage)
    slack.remove_body("ACL")
    sm = slack.build().compile()
    th0 = lk.joint_values(sm, sm.design_q)["med_R1"][0]
    values = th0 + np.radians(np.linspace(0.0, 20.0, 11))
    # both converged well below the comparison (the default tol 1e-10 is the comparison itself)
    tight = lk.ClosureOptions(tol=1e-13)
    ss = {be: lk.sweep(sm, "med_R1", values, options=tight, backend=be).raise_if_failed()
          for be in ("python", "compiled")}
    assert _rel(ss["compiled"].q, ss["python"].q) < 1e-10


def _flexible_knee() -> lk.Model:
    """The seed 003 flexible-ligament knee shape (4 free coordinates), with a joint damper."""
    b = lk.LinkageBuilder.from_linkage(M.flexible_knee_linkage())
    b.add_element(lk.JointDamper("damp", "med_R1", (0.5,)))
    return b.build().compile()


def test_equilibrium_and_modes_agree_on_both_backends():
    model = _flexible_knee()
    rng = np.random.default_rng(11)
    start = lk.close_loops(model, model.integrate(model.design_q, 0.02 * rng.standard_normal(model.nv))).q
    eq = {be: lk.equilibrium(model, start, backend=be).raise_if_failed() for be in ("python", "compiled")}
    assert eq["compiled"].backend == "compiled-vm" and eq["compiled"].stability == eq["python"].stability == "stable"
    assert _rel(eq["compiled"].q, eq["python"].q) < 1e-10
    assert _rel(eq["compiled"].reduced_stiffness, eq["python"].reduced_stiffness) < 1e-10
    b = lk.LinkageBuilder.from_linkage(M.four_bar(masses=True))
    b.set_gravity((0.0, -9.81, 0.0))
    b.add_element(lk.JointSpring("KD", "D", (5.0,), (-1.7,)))
    b.add_element(lk.JointDamper("CA", "A", (0.15,)))
    damped = b.build().compile()
    q_eq = lk.equilibrium(damped, backend="python").raise_if_failed().q
    modes = {be: lk.natural_frequencies(damped, q_eq, backend=be) for be in ("python", "compiled")}
    assert modes["compiled"].backend == "compiled-vm"
    assert modes["compiled"].frequencies_hz.size > 0
    assert _rel(modes["compiled"].frequencies_hz, modes["python"].frequencies_hz) < 1e-10
    assert _rel(modes["compiled"].damping_ratios, modes["python"].damping_ratios) < 1e-10


def test_backend_choice_is_reported_and_an_uncovered_model_falls_back():
    class GimmickLaw:
        """A user's tension-only law (the LigamentLaw protocol): the Python backend runs it, the
        tracer cannot."""
        slack_length = 0.1

        def force(self, length):
            return 500.0 * max(length - 0.1, 0.0)

        def energy(self, length):
            return 250.0 * max(length - 0.1, 0.0) ** 2

        def stiffness(self, length):
            return 500.0 if length > 0.1 else 0.0
    b = lk.LinkageBuilder.from_linkage(M.four_bar(masses=True))
    b.set_gravity((0.0, -9.81, 0.0))
    b.add_point("g_pt", "ground", (0.2, 0.4, 0.0), coordinates="global")
    b.add_point("c_pt", "coupler", (0.25, 0.3, 0.0), coordinates="global")
    b.add_element(lk.Ligament("gimmick", "g_pt", "c_pt", GimmickLaw()))
    model = b.build().compile()
    with pytest.raises(lk.SolverNotFoundError, match="unknown backend 'fast'"):
        lk.close_loops(model, backend="fast")
    # closure only needs the joints: compiled even with an element the tracer does not know
    assert lk.close_loops(model).backend == "compiled-vm"
    with pytest.raises(lk.UnsupportedModelError, match="GimmickLaw of 'gimmick'"):
        lk.equilibrium(model, backend="compiled")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = lk.simulate(model, lk.close_loops(model).q, None, 0.01, 1e-3)
    assert res.backend == "python" and "ligament law GimmickLaw of 'gimmick'" in res.backend_message
    assert any(issubclass(w.category, BackendWarning) and "gimmick" in str(w.message) for w in caught)
    assert res.converged and np.max(res.element_forces["gimmick"]) > 0.0
    # build time is paid once per model: a second identical model reuses the functions
    fresh = M.four_bar(0.15, 0.45, 0.35, 0.5123).compile()          # lengths no other test uses
    first = lk.close_loops(fresh, inputs={"A": 0.7})
    again = lk.close_loops(M.four_bar(0.15, 0.45, 0.35, 0.5123).compile(), inputs={"A": 0.7})
    assert first.build_time_s > 0.0 and again.build_time_s == 0.0
    np.testing.assert_array_equal(first.q, again.q)


def test_generated_c_is_built_once_into_the_cache_directory(tmp_path, monkeypatch):
    if find_compiler() is None:
        pytest.skip("no C compiler on this machine")
    monkeypatch.setenv("ARTHROLAB_CACHE_DIR", str(tmp_path))
    model = M.slider_crank().compile()
    vm = lk.close_loops(model, inputs={"A": 1.1}, backend="compiled")
    c = lk.close_loops(model, inputs={"A": 1.1}, backend="compiled-c")
    assert c.backend == "compiled-c" and c.build_time_s > 0.0
    np.testing.assert_allclose(c.q, vm.q, rtol=0, atol=1e-14)
    libraries = list((tmp_path / "compiled_fns").glob("*"))
    assert libraries and all(p.suffix in (".so", ".dll") for p in libraries)
    # a second compilation of the same function comes from the disk cache
    import casadi as ca
    x = ca.SX.sym("x", 2)
    fn = ca.Function("cache_probe", [x], [ca.sin(x) * x[0]])
    _, _, cached_first = compile_function(fn)
    loaded, _, cached_again = compile_function(fn)
    assert not cached_first and cached_again
    np.testing.assert_allclose(np.array(loaded([0.3, 0.4])).ravel(), np.sin([0.3, 0.4]) * 0.3, rtol=1e-15)


def test_auto_moves_a_model_to_generated_c_once_it_has_used_its_virtual_machine_time(tmp_path, monkeypatch):
    """"auto" runs a model on the SX virtual machine until the model has spent
    $ARTHROLAB_AUTO_C_AFTER_S seconds there, then on generated C (compiled then, its time in
    build_time_s); the results are identical to the bit. "never" keeps it on the VM; a value
    that is not seconds is refused by name."""
    if find_compiler() is None:
        pytest.skip("no C compiler on this machine")
    monkeypatch.setenv("ARTHROLAB_CACHE_DIR", str(tmp_path))
    model = M.four_bar(0.15, 0.45, 0.35, 0.4871).compile()           # lengths no other test uses
    q0 = lk.close_loops(model, inputs={"A": 0.6}, backend="python").q
    values = np.linspace(0.6, 0.6 + 2 * np.pi, 61)
    monkeypatch.setenv("ARTHROLAB_AUTO_C_AFTER_S", "never")
    data = model.create_data()
    on_vm = [lk.sweep(model, "A", values, q0, data=data) for _ in range(3)]
    assert {r.backend for r in on_vm} == {"compiled-vm"}
    from linkage.compiled_fns.runtime import vm_seconds
    spent = vm_seconds(model, ("sweep", ("A",)))
    assert spent == pytest.approx(sum(r.wall_time_s for r in on_vm))
    assert vm_seconds(model, ("closure", ("A",))) == 0.0           # counted by analysis
    # a threshold below what the model has spent: the next analyses run as C, on the same Data
    monkeypatch.setenv("ARTHROLAB_AUTO_C_AFTER_S", f"{0.5 * spent!r}")
    first_c = lk.sweep(model, "A", values, q0, data=data)
    again = lk.sweep(model, "A", values, q0, data=data)
    assert first_c.backend == again.backend == "compiled-c"
    assert first_c.build_time_s > 0.0 and again.build_time_s == 0.0
    np.testing.assert_array_equal(first_c.q, on_vm[0].q)
    # the closures of this model have not spent that time: still the VM, the same numbers
    closed = {be: lk.close_loops(model, inputs={"A": 1.3}, backend=be) for be in ("auto", "compiled-c")}
    assert closed["auto"].backend == "compiled-vm" and closed["compiled-c"].backend == "compiled-c"
    np.testing.assert_array_equal(closed["auto"].q, closed["compiled-c"].q)
    for bad in ("soon", "-1"):
        monkeypatch.setenv("ARTHROLAB_AUTO_C_AFTER_S", bad)
        with pytest.raises(lk.UsageError, match="ARTHROLAB_AUTO_C_AFTER_S"):
            lk.close_loops(model, inputs={"A": 1.3}, data=model.create_data())


def test_auto_stays_on_the_virtual_machine_when_the_compiler_fails(tmp_path, monkeypatch):
    """A compiler that fails on the probe function: "auto" warns once and stays on the VM, and
    "compiled-c" runs on the VM with the compiler's message."""
    monkeypatch.setenv("ARTHROLAB_CACHE_DIR", str(tmp_path))
    broken = tmp_path / "broken-cc"
    broken.write_text("#!/bin/sh\necho 'this compiler is broken' >&2\nexit 1\n")
    broken.chmod(0o755)
    monkeypatch.setenv("CC", str(broken))
    monkeypatch.setenv("ARTHROLAB_AUTO_C_AFTER_S", "0")
    model = M.slider_crank().compile()
    lk.close_loops(model, inputs={"A": 1.1}, backend="compiled")         # the model has its functions
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = lk.close_loops(model, inputs={"A": 1.2})
    assert res.backend == "compiled-vm" and res.converged
    assert any(issubclass(w.category, BackendWarning) and "failed on a test function" in str(w.message)
               for w in caught)
    # asked for C by name: the VM runs, and the result says why (the compiler's own words)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BackendWarning)
        asked = lk.close_loops(model, inputs={"A": 1.2}, backend="compiled-c")
    assert asked.backend == "compiled-vm" and "this compiler is broken" in asked.backend_message
    np.testing.assert_array_equal(asked.q, res.q)
    from linkage.compiled_fns.codegen import CodegenError
    assert issubclass(CodegenError, lk.ArthroError)        # a CLI reports it as one JSON document


def test_cli_json_reports_the_backend_and_the_times(capsys):
    """``simulate`` and ``position --sweep`` accept --backend and report backend, build_time_s and
    wall_time_s (the analysis alone); both backends give the same document otherwise."""
    import json
    from pathlib import Path

    from arthrolab.cli import main
    root = Path(__file__).resolve().parents[2]
    docs = {}
    for be in ("python", "compiled"):
        rc = main(["simulate", str(root / "examples" / "decks" / "pendulum_dynamics.imp"), "--t-end", "0.1",
                   "--backend", be, "--json", "--quiet"])
        sim = json.loads(capsys.readouterr().out)
        rc2 = main(["position", str(root / "examples" / "decks" / "fourbar.imp"), "--sweep", "JA", "0", "90", "15",
                    "--backend", be, "--json"])
        sw = json.loads(capsys.readouterr().out)
        assert rc == rc2 == 0
        for doc in (sim, sw):
            assert doc["backend"] == ("python" if be == "python" else "compiled-vm")
            assert doc["build_time_s"] >= 0.0 and doc["wall_time_s"] > 0.0
        docs[be] = (sim, sw)
    for a, b in zip(docs["python"], docs["compiled"]):
        for name, series in a["joints"].items():
            assert _rel(b["joints"][name], series) < 1e-10


def test_the_static_conservative_flag_is_that_of_evaluate_loads():
    from linkage.loads import loads_are_conservative
    from models import element_zoo
    spring = lk.LinkageBuilder.from_linkage(M.four_bar(masses=True))
    spring.add_element(lk.JointSpring("KD", "D", (3.0,), (-1.5,)))
    spring.add_element(lk.JointForce("push", "A", (0.2,)))            # on a tree coordinate: V = -f x
    planar = lk.LinkageBuilder("planar_force")
    planar.add_body("g", ground=True)
    planar.add_body("b", mass=1.0, inertia=[1.0, 1.0, 1.0])
    planar.add_joint("E", "planar", "g", "b", origin=(0, 0, 0), axis=(0, 0, 1))
    planar.add_element(lk.JointForce("push", "E", (1.0, None, None)))  # on a planar joint: no potential
    for model in (element_zoo().compile(), spring.build().compile(), _hopper(), _loaded_four_bar(),
                  planar.build().compile()):
        ref = lk.evaluate_loads(model, model.design_q).conservative
        assert loads_are_conservative(model) is ref, model.name


def _element_states_match(result: lk.EquilibriumResult, model: lk.Model, elements=None) -> None:
    """The result's potential and element states are those of evaluate_loads at its q."""
    from linkage.loads import evaluate_loads
    ref = evaluate_loads(model, result.q, elements=elements, wrenches=False)
    assert abs(result.potential - ref.potential) <= 1e-10 * max(1.0, abs(ref.potential))
    assert [(e.name, e.kind, e.slack) for e in result.elements] == [(e.name, e.kind, e.slack) for e in ref.elements]
    for got, want in zip(result.elements, ref.elements):
        assert _rel(got.force, want.force) < 1e-10 and _rel(got.energy, want.energy) < 1e-10
        assert (got.length is None) == (want.length is None)
        if want.length is not None:
            assert abs(got.length - want.length) < 1e-12


def test_equilibrium_element_states_come_from_the_compiled_outputs_as_evaluate_loads_gives_them(monkeypatch):
    """Springs, a slack and a taut ligament, a damper and a point force: the compiled result's
    states are built from its own tensions and lengths (no Python evaluation) and equal those of
    evaluate_loads; an element of another kind (a joint spring) takes the Python evaluation."""
    base = lk.LinkageBuilder.from_linkage(M.four_bar(masses=True))
    base.set_gravity((0.0, -9.81, 0.0))
    base.add_point("g_pt", "ground", (0.2, 0.4, 0.0), coordinates="global")
    base.add_point("c_pt", "coupler", (0.25, 0.3, 0.0), coordinates="global")
    base.add_point("g_far", "ground", (0.9, 0.9, 0.0), coordinates="global")
    base.add_element(lk.PointSpring("spring", "g_pt", "c_pt", 300.0, 0.05))
    base.add_element(lk.Ligament("taut", "g_pt", "c_pt", lk.ParabolicLinearLaw(400.0, 0.05)))
    base.add_element(lk.Ligament("slack", "g_far", "c_pt", lk.ParabolicLinearLaw(400.0, 5.0)))
    base.add_element(lk.PointDamper("damper", "g_pt", "c_pt", 0.4))
    base.add_element(lk.PointForce("push", "c_pt", 2.0, direction=(1.0, 0.0, 0.0)))
    model = base.build().compile()
    import importlib
    eq_module = importlib.import_module("linkage.analysis.equilibrium")
    calls = []
    python_evaluation = eq_module.evaluate_loads
    monkeypatch.setattr(eq_module, "evaluate_loads", lambda *a, **k: calls.append(1) or python_evaluation(*a, **k))
    results = {}
    for be in ("compiled", "python"):
        calls.clear()
        results[be] = lk.equilibrium(model, inputs={"A": 0.9}, backend=be).raise_if_failed()
        if be == "compiled":
            assert not calls, "the compiled equilibrium evaluated the loads in Python"
    assert results["compiled"].backend == "compiled-vm"
    slack = {e.name: e.slack for e in results["compiled"].elements}
    assert slack["slack"] and not slack["taut"]
    for res in results.values():
        _element_states_match(res, model)
    with_joint_spring = (*model.linkage.elements, lk.JointSpring("KD", "D", (5.0,), (-1.7,)))
    calls.clear()
    res = lk.equilibrium(model, inputs={"A": 0.9}, elements=with_joint_spring, backend="compiled").raise_if_failed()
    assert res.backend == "compiled-vm" and len(calls) == 1            # the final states only
    _element_states_match(res, model, with_joint_spring)


def test_one_compiled_equilibrium_serves_every_value_of_an_extra_load():
    """Equilibria under an extra point force of different magnitudes and directions (a drawer
    curve, its direction at each flexion): the first builds the compiled function, the others
    reuse it (the force vector is an input), and each agrees with the Python backend."""
    model = _flexible_knee()
    point = model.linkage.points[-1].name
    results = []
    for force, direction in ((0.0, (1.0, 0.0, 0.0)), (5.0, (1.0, 0.0, 0.0)), (12.5, (0.6, -0.8, 0.0))):
        extra = (*model.linkage.elements, lk.PointForce("drawer", point, force, direction=direction))
        compiled = lk.equilibrium(model, elements=extra, backend="compiled").raise_if_failed()
        python = lk.equilibrium(model, elements=extra, backend="python").raise_if_failed()
        assert _rel(compiled.q, python.q) < 1e-10 and abs(compiled.potential - python.potential) < 1e-9
        results.append(compiled)
    assert results[0].build_time_s > 0.0
    assert results[1].build_time_s == results[2].build_time_s == 0.0
    assert _rel(results[1].q, results[2].q) > 1e-6          # the loads did act


@pytest.mark.parametrize("method,integrator", [("ede", "rk4"), ("mde", "rk4"), ("newmark", "rk4")])
def test_generated_c_gives_the_virtual_machines_numbers_to_the_bit(method, integrator, loaded_four_bar,
                                                                   tmp_path, monkeypatch):
    """The same operations in the same order (no fused multiply-adds, codegen.C_FLAGS): a
    simulation on generated C equals the one on the SX virtual machine to the bit, so that
    "auto" moving to C changes only the time."""
    if find_compiler() is None:
        pytest.skip("no C compiler on this machine")
    monkeypatch.setenv("ARTHROLAB_CACHE_DIR", str(tmp_path))
    model, q0 = loaded_four_bar
    opts = lk.SimulationOptions(method=method, integrator=integrator)
    vm = lk.simulate(model, q0, None, 0.2, 2e-3, opts, backend="compiled")
    c = lk.simulate(model, q0, None, 0.2, 2e-3, opts, backend="compiled-c")
    assert vm.converged and c.converged and c.backend == "compiled-c"
    np.testing.assert_array_equal(c.q, vm.q)
    np.testing.assert_array_equal(c.v, vm.v)


@pytest.mark.parametrize("backend_name", ["python", "compiled"])
def test_extra_elements_on_unknown_points_or_with_a_repeated_name_are_refused_by_name(backend_name):
    """equilibrium(elements=...): a load on a point the model lacks, or two elements of one name
    (their states would overwrite each other in the result's JSON), is a ModelError naming it."""
    model = M.four_bar(masses=True).compile()
    bad_point = (lk.PointForce("push", "nowhere", 1.0, direction=(1.0, 0.0, 0.0)),)
    with pytest.raises(lk.ModelError, match="element 'push': unknown point 'nowhere'"):
        lk.equilibrium(model, inputs={"A": 0.5}, elements=bad_point, backend=backend_name)
    twice = (lk.PointForce("push", "coupler_point", 1.0, direction=(1.0, 0.0, 0.0)),) * 2
    with pytest.raises(lk.ModelError, match="two elements are named 'push'"):
        lk.equilibrium(model, inputs={"A": 0.5}, elements=twice, backend=backend_name)
