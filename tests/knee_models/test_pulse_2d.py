"""Pulse experiments on the 2D knee (knee_models.pulse_2d): the response to a pulse, seed 000
Table 3.1 and the seed-001 findings table. Coarse steps (dt = 1e-3 s: the peaks agree with
dt = 1e-4 s to 0.1 %) keep this file fast."""
from __future__ import annotations

import argparse
import contextlib
import io
import json

import numpy as np
import pytest

import linkage as lk
from knee_models import cli as knee_cli
from knee_models import engin_2d as E
from knee_models import pulse_2d as P

DT = 1e-3


@pytest.fixture(scope="module")
def long_run():
    """Seed 001 Fig 5a: 100 N rectangular, 0.15 s, run past the turning point."""
    return P.pulse_response(amplitude_N=100.0, duration_s=0.15, t_end_s=0.3, dt_s=DT)


def test_response_is_consistent_and_frozen(long_run):
    r = long_run
    assert r.converged, r.message
    assert r.setup == E.DEFAULT_SETUP.name and r.t_s[-1] == pytest.approx(0.3)
    assert r.max_closure_residual < 1e-9                      # MDE: closed after every step
    assert r.min_contact_force_N >= -E.RELEASE_FORCE_N         # a unilateral contact pulls at most its band
    np.testing.assert_allclose(r.group_force_N("ACL"), r.ligament_force_N["ACL_anterior"] + r.ligament_force_N["ACL_posterior"])
    assert r.peak_group_force_N["ACL"] == pytest.approx(float(np.max(r.group_force_N("ACL"))))
    for a in (r.t_s, r.flexion_deg, r.contact_force_N, *r.ligament_force_N.values()):
        assert not a.flags.writeable
    json.dumps(r.as_dict(), allow_nan=False)
    with pytest.raises(lk.ModelError, match="unknown ligament group"):
        r.group_force_N("meniscus")


def test_the_joint_opens_instead_of_pulling_and_closes_again(long_run):
    r = long_run
    assert r.open_intervals, "the 0.15 s pulse lifts the tibia off the condyle (every ligament slack at the start)"
    for o in r.open_intervals:
        if o.t_close_s is None:
            continue
        inside = (r.t_s > o.t_open_s + 1e-9) & (r.t_s < o.t_close_s - 1e-9)
        assert np.all(r.contact_force_N[inside] == 0.0)
    assert [e.kind for e in r.events][0] == "release"


def test_turning_point_is_where_the_extension_reverses(long_run):
    r = long_run
    assert r.turning_point_s is not None and r.turning_point_s < r.t_s[-1]
    k = int(np.searchsorted(r.t_s, r.turning_point_s))
    assert r.extension_at_turning_point_deg == pytest.approx(r.flexion_deg[0] - r.flexion_deg[k])
    assert r.flexion_deg[k] == pytest.approx(np.min(r.flexion_deg[: k + 1]))
    assert np.max(r.flexion_deg[k:]) > r.flexion_deg[k] + P.TURNING_POINT_BAND_DEG      # it reverses
    t, idx = P.turning_point(np.arange(5.0), np.array([3.0, 2.0, 1.0, 1.2, 1.7]))
    assert (t, idx) == (2.0, 2)
    assert P.turning_point(np.arange(4.0), np.array([3.0, 2.0, 1.0, 1.2])) == (None, None)


def test_findings_table_applies_the_seed_criteria_to_the_numbers():
    table = P.seed_001_findings(amplitudes_N=(100.0,), durations_s=(0.15,), dt_s=DT, t_end_s=0.2)
    by = {f.key: f for f in table.findings}
    hyper = by["hyperextension"]
    assert hyper.reproduced == (hyper.numbers["max_hyperextension_deg"] <= P.SEED_HYPEREXTENSION_DEG)
    lengths = by["length_changes"]
    n = lengths.numbers
    assert lengths.reproduced == (n["ACL_change_pct"] > 0 and n["MCL_change_pct"] > 0 and n["LCL_change_pct"] > 0
                                  and n["PCL_change_pct"] < 0)
    acl = by["acl_above_collaterals"]
    assert acl.reproduced == (acl.numbers["ratio"] > 2.0)
    # a trend needs two pulses at least: with one, the finding is not evaluated (and says so)
    assert by["turning_sooner_shorter_pulse"].reproduced is None
    json.dumps(table.as_dict(), allow_nan=False)


@pytest.fixture(scope="module")
def comparison():
    return P.method_comparison(dt_s=DT, runs=(("mde", "rk4"), ("mde", "semi_implicit_euler"), ("mde", "euler")))


def test_table_3_1_rows_side_by_side_with_the_extension_at_the_turning_point(comparison):
    """Seed 000 Table 3.1 (100 N, 0.05 s): the semi-implicit update stays near RK4 + MDE, the
    explicit one does not survive this step on the stiff ligaments; every row that converged
    reached its turning point within the run."""
    ref = comparison.row("mde", "rk4")
    assert ref.converged and ref.turning_point_s < comparison.t_end_s
    assert ref.contact_dev_pct == 0.0 and ref.extension_dev_pct == 0.0
    semi = comparison.row("mde", "semi_implicit_euler")
    assert semi.converged and abs(semi.extension_dev_pct) < 2.0 and abs(semi.acl_dev_pct) < 15.0
    explicit = comparison.row("mde", "euler")
    if explicit.converged:        # it turned before it blew up: the window to its turning point shows how far off
        worst = max(abs(explicit.contact_dev_pct), abs(explicit.acl_dev_pct), abs(explicit.extension_dev_pct))
        assert worst > 10.0 and "went on" in explicit.message
    else:
        assert np.isnan(explicit.contact_dev_pct)                  # failed rows carry NaN, not numbers
    with pytest.raises(lk.ModelError, match="no row"):
        comparison.row("ede", "rk4")


def test_newmark_damping_option_is_checked():
    with pytest.raises(lk.ModelError):
        E.simulation_options("newmark", newmark_damping=-0.1)


def test_unknown_pulse_shape_and_bad_amplitude_raise():
    with pytest.raises(lk.ModelError, match="known"):
        P.pulse_waveform("triangle", 1.0, 0.1)
    with pytest.raises(lk.ModelError, match="amplitude"):
        P.pulse_response(amplitude_N=-1.0)


def _ns(**kw):
    return argparse.Namespace(**kw)


def test_cli_pulse_prints_one_json_document_with_the_issue_keys():
    args = _ns(setup=E.DEFAULT_SETUP.name, shape="exp-sine", amplitude=100.0, duration=0.02, method="mde",
               integrator="rk4", dt=DT, t_end=None, gravity=False, plot=None, html=None, json=True)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = knee_cli.cmd_pulse(args)
    doc = json.loads(buf.getvalue())
    assert rc == 0 and doc["status"] == "converged"
    for key in ("t_s", "flexion_deg", "contact_force_N", "ligament_force_N", "ligament_length_m",
                "femoral_contact_x_m", "tibial_contact_u_m", "peak_contact_force_N", "peak_group_force_N",
                "max_extension_deg", "start_rule", "start_free_slide_m", "wall_time_s", "status"):
        assert key in doc
    assert set(doc["ligament_force_N"]) == set(E.DEFAULT_SETUP.ligament_names)


def test_figures_of_a_response_and_of_the_laxity_bench(long_run, tmp_path):
    from knee_models import figures_2d, laxity
    p = figures_2d.plot_pulse(long_run, str(tmp_path / "pulse.png"))
    rep = laxity.laxity_report(laxity.reference_knee(), flexions_deg=(0.0,), forces_N=(0.0, 89.0),
                               path_flexions_deg=(0.0, 5.0), hyperextension_flexions_deg=(0.0, -2.0))
    q = figures_2d.plot_laxity([rep], str(tmp_path / "laxity.png"))
    for path in (p, q):
        assert (tmp_path / path.split("/")[-1]).stat().st_size > 10_000
