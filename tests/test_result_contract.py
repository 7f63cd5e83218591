"""The result contract over every public result type of linkage, knee_models and lowerlimb.

Every result is a frozen dataclass built on :class:`linkage.results.StatusMixin`, its arrays are
read-only (also inside mappings and tuples), ``status`` is a :class:`SolverStatus` (or its string
value), ``converged`` agrees with it, ``raise_if_failed`` returns a converged result and raises
the type's named error (carrying the result) on a failed copy, and ``diagnostics()`` (and
``as_dict()`` / ``summary()`` where the type has them) is plain JSON without NaN.

The instances are real, cheap runs (coarse steps, few frames); the list of types is found by
walking the subclasses of StatusMixin after importing every module, so that a new result type
without an instance here fails :func:`test_every_public_result_type_has_an_instance`.
"""
from __future__ import annotations

import dataclasses
import functools
import importlib
import json
import pkgutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

import linkage as lk
from linkage.exceptions import ConvergenceError
from linkage.results import SolverStatus, StatusMixin

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("linkage", "knee_models", "lowerlimb")


def _public_result_types() -> list[type]:
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        for info in pkgutil.walk_packages(mod.__path__, prefix=pkg + "."):
            importlib.import_module(info.name)
    seen: list[type] = []
    stack = list(StatusMixin.__subclasses__())
    while stack:
        cls = stack.pop()
        stack.extend(cls.__subclasses__())
        if not cls.__name__.startswith("_") and cls.__module__.split(".")[0] in PACKAGES and cls not in seen:
            seen.append(cls)
    return sorted(seen, key=lambda c: c.__name__)


# ---------------------------------------------------------------------- cheap real instances
def _pendulum() -> lk.Linkage:
    b = lk.LinkageBuilder("pendulum")
    b.add_body("g", ground=True)
    b.add_body("rod", mass=2.0, com=(0.5, 0.0, 0.0), inertia=[1e-3, 2 / 12, 2 / 12])
    b.add_joint("hinge", "revolute", "g", "rod", origin=(0, 0, 0), axis=(0, 0, 1), input=True)
    b.add_point("tip", "rod", (1.0, 0.0, 0.0))
    b.set_gravity((0.0, -9.81, 0.0))
    return b.build()


@functools.cache
def _four_bar() -> tuple[Any, np.ndarray]:
    from linkage import mechanisms as M
    model = M.four_bar().compile()
    return model, lk.close_loops(model).q


@functools.cache
def _linkage_results() -> dict[str, Any]:
    model, q = _four_bar()
    vel = lk.velocity(model, q, {"A": 1.0})
    pend = _pendulum()
    pm = pend.compile()
    pq = pm.configuration_from_joints({"hinge": 0.3})
    from linkage.analysis.pulses import impulse_duration_sweep
    pulses = impulse_duration_sweep(pend, pq, None, point="tip", direction=(0.0, 1.0, 0.0), impulse_Ns=0.1,
                                    durations_s=(0.01,), t_after_s=0.002, dt=2e-3,
                                    options=lk.SimulationOptions(method="newmark"))
    from linkage import run_deck
    from linkage.io import read_deck
    return {
        "ClosureResult": lk.close_loops(model, q, {"A": 0.7}),
        "SweepResult": lk.sweep(model, "A", [0.6, 0.7, 0.8], q),
        "VelocityResult": vel,
        "AccelerationResult": lk.acceleration(model, q, vel.v, {"A": 0.0}),
        "MobilityResult": lk.mobility(model, q),
        "TopologyResult": lk.topology(model),
        "StaticForcesResult": lk.static_forces(pm, pq, ["hinge"]),
        "EquilibriumResult": lk.equilibrium(pm, pq),
        "ModesResult": lk.natural_frequencies(pm, lk.equilibrium(pm, pq).q),
        "InverseDynamicsResult": lk.inverse_dynamics(pm, pq, np.zeros(1), np.array([1.0])),
        "ImpactResult": lk.impact(pm, pq, np.zeros(pm.nv), [lk.Impulse("tip", (0.0, 1.0, 0.0))]),
        "SimulationResult": lk.simulate(pm, pq, None, 0.01, 2e-3),
        "PulseSweepResult": pulses,
        "PulseRun": pulses.runs[0],
        "DeckRun": run_deck(read_deck(ROOT / "examples" / "decks" / "fourbar.imp", length_unit_m=0.0254)),
    }


@functools.cache
def _knee_results() -> dict[str, Any]:
    from knee_models import calibration_2d, impact_2d, imp_anatomical, imp_knee, patella_2d, pulse_2d
    deck = imp_knee.read_knee_deck()
    lower = imp_knee.lower_pair_analysis(deck)
    anatomical = imp_anatomical.anatomical_analysis(step_deg=5.0, stop_deg=10.0)
    comparison = pulse_2d.method_comparison(duration_s=0.004, t_end_s=0.004, dt_s=1e-3, runs=(("mde", "rk4"),))
    findings = pulse_2d.seed_001_findings(dt_s=1e-3, t_end_s=0.004, amplitudes_N=(100.0,), durations_s=(0.15,))
    calibration = calibration_2d.calibrate_cruciates(grid_m=(0.0, 0.008), flexions_deg=(0.0, 55.0), max_rounds=1)
    return {
        "LowerPairAnalysis": lower,
        "KneeForces": lower.forces,
        "TensionOnlyResult": lower.tension_only,           # seed 003's removal of compressed links
        "TensionOnlyStep": lower.tension_only.steps[0],
        "HeldAnalysis": imp_knee.held_analysis(deck),
        "RigidAnalysis": imp_knee.rigid_analysis(deck),
        "FlexibleAnalysis": imp_knee.flexible_analysis(deck),
        "AnatomicalAnalysis": anatomical,
        "AnatomicalPath": anatomical.path,
        "PulseResponse": pulse_2d.pulse_response(duration_s=0.004, t_end_s=0.004, dt_s=1e-3),
        "MethodComparison": comparison,
        "MethodRow": comparison.rows[0],
        "FindingsTable": findings,
        "Finding": findings.findings[0],
        "ImpactRatio": impact_2d.impact_ratio(35.0),
        "CalibrationRun": calibration,
        "KickResult": patella_2d.kick(duration_s=0.004, t_end_s=0.004, dt_s=1e-3),
    }


@functools.cache
def _knee3d_results() -> dict[str, Any]:
    from knee_models import knee_3d as k3, knee_3d_laxity as kl, knee_3d_sensitivity as ks
    knee = k3.build_knee_3d()
    short = k3.Pulse("anterior", 50.0, 0.004)
    comparison = k3.method_comparison_3d(pulse=short, dt_s=2e-3, t_end_s=0.004, runs=(("mde", "rk4"), ("newmark", "-")))
    curve = kl.laxity_curve(knee, "varus_valgus", 0.0, (2.0,))
    spec = ks.StudySpec(parameters=(ks.Parameter("ACL", "stiffness_factor", 0.8, 1.2),), n_base=2,
                        pulse_duration_s=0.004, dt_s=2e-3, t_end_s=0.004, drawer_flexion_deg=None)
    return {
        "Knee3DStatic": k3.static_equilibrium(knee),
        "Knee3DResponse": k3.pulse_response_3d(pulse=short, dt_s=2e-3, t_end_s=0.004),
        "MethodComparison3D": comparison, "MethodRow3D": comparison.rows[0],
        "PlanarCheck": k3.planar_symmetry_check(dt_s=2e-3, t_end_s=0.004),
        "LaxityCurve3D": curve, "LaxityPoint3D": curve.points[0],
        "PassivePath3D": kl.passive_path_3d(knee, (0.0,), torque_Nm=1.0),
        "LaxityTable3D": kl.laxity_table(plan=(("varus_valgus", 0.0, (2.0,)),), path=False),
        "SensitivityResult": ks.sensitivity_study(spec, bootstrap=0),
    }


@functools.cache
def _laxity_results() -> dict[str, Any]:
    from knee_models import laxity
    rep = laxity.laxity_report(laxity.reference_knee(), flexions_deg=(0.0,), forces_N=(0.0, 20.0),
                               path_flexions_deg=(0.0,), hyperextension_flexions_deg=(0.0,))
    curve = rep.drawer[0]
    return {"LaxityReport": rep, "DrawerCurve": curve, "PassiveState": curve.passive, "LaxityState": curve.states[0],
            "PassivePath": rep.passive, "HyperextensionCurve": rep.hyperextension}


@functools.cache
def _limb_results() -> dict[str, Any]:
    from lowerlimb.gait import StanceWindow, load_default_trial
    from lowerlimb.loads import run_all_cases, run_gait_loads
    trial = load_default_trial()
    hs = trial.stance.heel_strike_s
    short = dataclasses.replace(trial, stance=StanceWindow(hs + 0.05, hs + 0.08, trial.stance.threshold_N))
    loads = run_gait_loads(short, figures=False)
    from lowerlimb.distribution import distribute_over_frames
    from lowerlimb.inverse_dynamics import limb_motion, spatial_inverse_dynamics
    from lowerlimb.loads import build_frame_problems, build_limb_model
    model = build_limb_model("hinge")
    series = spatial_inverse_dynamics(model, limb_motion(short))
    problems = [fp.problem for fp in build_frame_problems(model, series, "III")]
    sequence = distribute_over_frames(problems[:2])
    return {
        "GaitLoadsResult": loads,
        "AllCasesResult": run_all_cases(short, cases=("III",)),
        "JointLoadSeries": series,
        "DistributionSequenceResult": sequence,
        "MuscleDistributionResult": sequence.results[0],
    }


_TINY_OSIM = """<?xml version="1.0"?>
<OpenSimDocument Version="40000"><Model name="tiny"><gravity>0 -9.81 0</gravity>
 <BodySet><objects><Body name="link"><mass>1</mass><mass_center>0 -0.5 0</mass_center>
  <inertia>0.1 0.01 0.1 0 0 0</inertia></Body></objects></BodySet>
 <JointSet><objects><PinJoint name="hinge"><socket_parent_frame>/ground</socket_parent_frame>
  <socket_child_frame>/bodyset/link</socket_child_frame>
  <coordinates><Coordinate name="theta"><range>-3 3</range></Coordinate></coordinates></PinJoint></objects></JointSet>
 <ForceSet><objects><Thelen2003Muscle name="flexor"><max_isometric_force>500</max_isometric_force>
  <optimal_fiber_length>0.1</optimal_fiber_length><tendon_slack_length>0.45</tendon_slack_length>
  <GeometryPath><PathPointSet><objects>
   <PathPoint name="o"><socket_parent_frame>/ground</socket_parent_frame><location>0.05 0.2 0</location></PathPoint>
   <PathPoint name="i"><socket_parent_frame>/bodyset/link</socket_parent_frame><location>0.05 -0.3 0</location></PathPoint>
  </objects></PathPointSet></GeometryPath></Thelen2003Muscle></objects></ForceSet>
</Model></OpenSimDocument>"""


@functools.cache
def _opensim_results() -> dict[str, Any]:
    import tempfile
    from lowerlimb.opensim import read_osim
    from lowerlimb.opensim.reactions import joint_reactions
    from lowerlimb.opensim.static_optimization import frame_systems, static_optimization
    from lowerlimb.opensim.trial import Actuator, read_kinematics
    from lowerlimb.outputs import write_sto
    t = np.linspace(0.0, 0.2, 21)
    with tempfile.TemporaryDirectory(prefix="arthrolab-contract-") as tmp:
        folder = Path(tmp)
        (folder / "tiny.osim").write_text(_TINY_OSIM)
        model = read_osim(folder / "tiny.osim")
        write_sto(folder / "q.sto", "Coordinates", t, ["theta"], (0.3 * np.sin(10.0 * t))[:, None])
        kin = read_kinematics(model, folder / "q.sto")
    reserve = (Actuator("reserve", "coordinate", 10.0, -100.0, 100.0, coordinate="theta"),)
    result = static_optimization(frame_systems(model, kin, actuators=reserve, t0=0.05, t1=0.1))
    return {"StaticOptimizationResult": result,
            "JointReactions": joint_reactions(model, kin, result, actuators=reserve, joints=("hinge",), t0=0.05, t1=0.1)}


FACTORIES: dict[str, Callable[[], dict[str, Any]]] = {}
for _factory, _names in ((_linkage_results, (
        "ClosureResult", "SweepResult", "VelocityResult", "AccelerationResult", "MobilityResult", "TopologyResult",
        "StaticForcesResult", "EquilibriumResult", "ModesResult",
        "InverseDynamicsResult", "ImpactResult", "SimulationResult", "PulseSweepResult", "PulseRun", "DeckRun")),
        (_knee_results, ("LowerPairAnalysis", "KneeForces", "TensionOnlyResult", "TensionOnlyStep", "HeldAnalysis",
                         "RigidAnalysis", "FlexibleAnalysis",
                         "AnatomicalAnalysis", "AnatomicalPath", "PulseResponse", "MethodComparison", "MethodRow",
                         "FindingsTable", "Finding", "ImpactRatio", "CalibrationRun", "KickResult")),
        (_knee3d_results, ("Knee3DStatic", "Knee3DResponse", "MethodComparison3D", "MethodRow3D", "PlanarCheck",
                           "LaxityCurve3D", "LaxityPoint3D", "PassivePath3D", "LaxityTable3D", "SensitivityResult")),
        (_laxity_results, ("LaxityReport", "DrawerCurve", "PassiveState", "LaxityState", "PassivePath",
                           "HyperextensionCurve")),
        (_limb_results, ("GaitLoadsResult", "AllCasesResult", "JointLoadSeries", "DistributionSequenceResult",
                         "MuscleDistributionResult")),
        (_opensim_results, ("StaticOptimizationResult", "JointReactions"))):
    for _name in _names:
        FACTORIES[_name] = _factory


def _instance(name: str) -> Any:
    return FACTORIES[name]()[name]


# ---------------------------------------------------------------------- the contract
def test_every_public_result_type_has_an_instance():
    names = {c.__name__ for c in _public_result_types()}
    assert names == set(FACTORIES), (f"result types without an instance here: {sorted(names - set(FACTORIES))}; "
                                     f"listed but not StatusMixin results: {sorted(set(FACTORIES) - names)}")


def _arrays(value: Any, where: str) -> list[tuple[str, np.ndarray]]:
    if isinstance(value, np.ndarray):
        return [(where, value)]
    if isinstance(value, Mapping):
        return [a for k, v in value.items() for a in _arrays(v, f"{where}[{k!r}]")]
    if isinstance(value, (tuple, list)) and not any(isinstance(v, StatusMixin) for v in value):
        return [a for k, v in enumerate(value) for a in _arrays(v, f"{where}[{k}]")]
    return []


def _strict_json(doc: Any, what: str) -> None:
    def walk(x: Any, where: str) -> None:
        if isinstance(x, dict):
            for k, v in x.items():
                assert isinstance(k, str), f"{what}: key {k!r} at {where} is not a str"
                walk(v, f"{where}.{k}")
        elif isinstance(x, list):
            for k, v in enumerate(x):
                walk(v, f"{where}[{k}]")
        else:
            assert x is None or type(x) in (bool, int, float, str), f"{what}: {type(x).__name__} at {where}"
    walk(doc, "")
    json.dumps(doc, allow_nan=False)


@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_result_contract(name):
    res = _instance(name)
    cls = type(res)
    assert cls.__name__ == name and isinstance(res, StatusMixin)
    assert dataclasses.is_dataclass(res) and cls.__dataclass_params__.frozen     # type: ignore[attr-defined]
    first = dataclasses.fields(res)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(res, first, getattr(res, first))
    for f in dataclasses.fields(res):
        for where, arr in _arrays(getattr(res, f.name), f"{name}.{f.name}"):
            assert not arr.flags.writeable, f"{where} is writeable"

    status = res.status
    assert isinstance(status, SolverStatus) or status in {s.value for s in SolverStatus}, status
    value = status.value if isinstance(status, SolverStatus) else status
    assert res.status_value == value and res.converged == (value == "converged")
    if res.converged:
        assert res.raise_if_failed() is res

    failed_status: Any = SolverStatus.MAX_ITER if isinstance(status, SolverStatus) else SolverStatus.MAX_ITER.value
    failed = dataclasses.replace(res, status=failed_status)
    assert not failed.converged
    with pytest.raises(ConvergenceError) as info:
        failed.raise_if_failed()
    assert type(info.value) is cls.failure_errors.get("max_iter", cls.failure_error)
    assert info.value.result is failed and str(info.value)

    _strict_json(res.diagnostics(), f"{name}.diagnostics()")
    assert res.diagnostics()["status"] == value
    for method in ("as_dict", "summary"):
        if callable(getattr(res, method, None)):
            _strict_json(getattr(res, method)(), f"{name}.{method}()")


def test_named_errors_of_the_failures():
    from linkage.exceptions import ClosureError, InfeasibleDistributionError, SingularConfigurationError
    assert lk.ClosureResult.failure_error is ClosureError and lk.SweepResult.failure_error is ClosureError
    assert lk.StaticForcesResult.failure_error is SingularConfigurationError
    from lowerlimb.distribution import MuscleDistributionResult
    res = _instance("MuscleDistributionResult")
    with pytest.raises(InfeasibleDistributionError):
        dataclasses.replace(res, status=SolverStatus.INFEASIBLE).raise_if_failed()
    assert MuscleDistributionResult.failure_errors["infeasible"] is InfeasibleDistributionError
