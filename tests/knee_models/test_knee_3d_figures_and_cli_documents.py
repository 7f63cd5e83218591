"""knee_models.cli_3d documents and knee_models.knee_3d_figures: the contact intervals of the JSON
tile the run and agree with the contact forces; a failed run or failed drawer points are marked
in the figures, never drawn as results."""
from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
import pytest

import linkage as lk
from knee_models import cli_3d
from knee_models import knee_3d as k3
from knee_models import knee_3d_figures as figs
from knee_models.knee_3d_laxity import laxity_curve

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _parse(*argv: str) -> argparse.Namespace:
    top = argparse.ArgumentParser()
    cli_3d.register(top.add_subparsers(dest="command"))
    return top.parse_args(["knee3d", *argv])


def test_cli_3d_pulse_document_contact_intervals_tile_the_run_and_match_the_forces():
    """Varus moment, valley reading: the lateral compartment opens and closes again. Per condyle
    the open and closed intervals cover [0, t_end] without gaps or overlaps, the force is zero
    strictly inside an open interval and compressive strictly inside a closed one."""
    args = _parse("pulse", "--reading", "valley", "--kind", "varus", "--amplitude", "25", "--duration", "0.04",
                  "--shape", "exp-sine", "--t-end", "0.1", "--dt", "2e-3", "--quiet")
    doc = cli_3d.pulse_document(args)
    assert doc["status"] == "converged"
    t = np.array(doc["t_s"])
    assert doc["contact_points"]["lateral"]["open_intervals"], "the varus moment should open the lateral side"
    for condyle, c in doc["contact_points"].items():
        spans = sorted([(o["t_open_s"], o["t_close_s"] if o["t_close_s"] is not None else t[-1], "open")
                        for o in c["open_intervals"]]
                       + [(s["t_from_s"], s["t_to_s"], "closed") for s in c["closed_intervals"]])
        assert spans[0][0] == 0.0 and spans[-1][1] == pytest.approx(t[-1], abs=1e-12)
        for (_, end, _), (start, _, _) in zip(spans, spans[1:]):
            assert start == pytest.approx(end, abs=1e-12), condyle
        force = np.array(doc["contact_force_N"][condyle])
        for start, end, kind in spans:
            inside = (t > start + 1e-9) & (t < end - 1e-9)
            if kind == "open":
                assert np.all(force[inside] == 0.0), condyle
            else:
                assert np.all(force[inside] > 0.0), condyle


@pytest.fixture(scope="module")
def stopped_run() -> k3.Knee3DResponse:
    """Explicit Euler at dt = 1e-3 diverges on the 0.2 s anterior pulse (benchmarks/knee3d.py)."""
    r = k3.pulse_response_3d(pulse=k3.Pulse("anterior", 100.0, 0.1), method="ede", integrator="euler", dt_s=1e-3,
                             t_end_s=0.2)
    assert not r.converged
    return r


def test_a_failed_pulse_run_is_named_in_its_figure(stopped_run, tmp_path):
    title = figs.pulse_title(stopped_run)
    assert stopped_run.status_value.upper() in title and stopped_run.message in title
    path = figs.plot_pulse_3d(stopped_run, tmp_path / "stopped.png")
    assert open(path, "rb").read(8) == PNG_SIGNATURE


def test_failed_drawer_points_are_marked_not_drawn(tmp_path):
    knee = k3.build_knee_3d()
    curve = laxity_curve(knee, "drawer", 25.0, (89.0,))
    assert curve.converged
    assert figs.drawer_label(curve) == "model 25 deg"
    holed = curve.displacement.copy()
    holed[0] = np.nan                      # one point as a failed solve leaves it
    failed = replace(curve, displacement=holed, status=lk.SolverStatus.MAX_ITER)
    assert figs.drawer_label(failed) == f"model 25 deg (1 of {curve.loads.size} points failed: x)"
    path = figs.plot_drawer_3d([curve, failed], tmp_path / "drawer.png", "drawer")
    assert open(path, "rb").read(8) == PNG_SIGNATURE
    with pytest.raises(lk.ModelError, match="drawer LaxityCurve3D"):
        figs.plot_drawer_3d([curve, "not a curve"], tmp_path / "bad.png")


def test_a_failed_run_reports_no_peaks(stopped_run):
    """The peak of part of a run is not the run's peak: NaN (null in JSON), with the status."""
    assert all(np.isnan(v) for v in stopped_run.peak_contact_force_N.values())
    assert all(np.isnan(v) for v in stopped_run.peak_ligament_force_N.values())
    doc = stopped_run.as_dict()
    assert doc["status"] == stopped_run.status_value != "converged"
    assert set(doc["peak_contact_force_N"].values()) == {None}
    assert {c["peak_force_N"] for c in doc["contact_points"].values()} == {None}
