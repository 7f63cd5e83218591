"""Seed 003 IMP knee: the repaired appendix deck and its lower-pair, rigid and flexible models."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import linkage
from knee_models import imp_knee as k

ROOT = Path(__file__).resolve().parents[2]
DECK = str(k.DECK_PATH)


@pytest.fixture(scope="module")
def deck():
    return k.read_knee_deck()


@pytest.fixture(scope="module")
def lower(deck):
    return k.lower_pair_analysis(deck)


@pytest.fixture(scope="module")
def rigid(deck):
    return k.rigid_analysis(deck)


def test_deck_names_match_fig7_joint_and_link_lists(deck):
    lk = deck.linkage
    assert [j.name for j in lk.joints] == [f"JT{i}" for i in range(1, 19)]
    assert sorted(b.name for b in lk.bodies) == sorted("FR A B C D E F G H I J K L M".split())
    types = [j.type.value for j in lk.joints]
    assert types.count("revolute") == 10 and types.count("spheric") == 4 and types.count("universal") == 4
    assert [p.name for p in lk.points] == ["PT1", "PT2", "PT3", "PT4"]


def test_deck_frames_compatible_except_author_rounding_of_jt18(deck):
    # section 3.4: only JT18 misses (author's 2-digit data, 0.055 deg); every OCR repair assembles
    assert len(deck.warnings) == 1 and "JT18" in deck.warnings[0]


def test_equivalent_linkages_same_structure_at_x0_and_x2(deck):
    lk = deck.linkage
    for a, b in zip(("JT1", "JT2", "JT3", "JT4", "JT5"), ("JT6", "JT7", "JT8", "JT9", "JT10")):
        ja, jb = lk.joint(a), lk.joint(b)
        np.testing.assert_allclose(ja.frame1.rotation, jb.frame1.rotation, atol=1e-12)
        d = (jb.frame1.translation - ja.frame1.translation) / k.LENGTH_UNIT_M
        assert d[0] == pytest.approx(2.0) and abs(d[2]) < 1e-12
        if a != "JT2":      # JT2 (1.0 in) vs JT7 (1.25 in): the scan's two frontal femoral radii
            assert abs(d[1]) < 1e-12


def test_fig8_topology_five_loops_J18_L14(lower):
    assert (lower.joints, lower.links, lower.loops) == (18, 14, 5)
    assert lower.loops == lower.joints - lower.links + 1


def test_eq1_count_F0_and_rank_mobility_first_order_singular(lower):
    assert lower.eq1 == 0 == lower.grubler_spatial
    assert lower.mobility == 1 and lower.finite_mobility == 0 and lower.singular
    # the four lines of the two common normals and the two collaterals lie in z = 0
    assert lower.coplanar_lines_rank == 3


def test_deck_force_analysis_is_infeasible_for_rigid_links(lower):
    assert lower.forces.status == "infeasible"
    assert all(v is None for v in lower.forces.ligament_force.values())
    tw = lower.tibia_twist
    np.testing.assert_allclose(tw["direction"], [-0.5128, 0.8585, 0.0], atol=1e-3)
    assert abs(tw["pitch_in"]) < 1e-5


def test_one_slack_ligament_gives_F1_by_eq1(lower):
    for lig, row in lower.removal_mobility.items():
        assert row["eq1"] == 1
    assert lower.removal_mobility["J"]["mobility"] == 1 and not lower.removal_mobility["J"]["singular"]
    assert lower.removal_mobility["K"]["mobility"] == 1
    assert lower.removal_mobility["L"]["mobility"] == 2 and lower.removal_mobility["M"]["mobility"] == 2


def test_tension_only_procedure_stops_at_round_one(lower):
    t = lower.tension_only
    assert t.status is linkage.SolverStatus.INFEASIBLE and t.removed == () and len(t.steps) == 1


def test_tibia_equilibrium_with_collateral_slack_and_input_held(deck):
    # a determinate case: K slack (regular F = 1), the 1-DOF input JT6 held -> tibia balance
    sw, model, joint = k.slack_path(deck, stop_deg=0.0)
    res = k._forces(model, sw.q[0], ("J", "L", "M"), (joint,))
    assert res.status == "converged"
    assert res.tibia_residual < 1e-9
    assert all(v is not None for v in res.ligament_force.values())


def test_fig3_rigid_model_counts_N6_G4_H2_U4(rigid):
    assert (rigid.links, rigid.joints, rigid.loops) == (6, 10, 5)
    assert rigid.eq1 == 0 == rigid.grubler_spatial and rigid.slack_eq1 == 1
    assert rigid.mobility == 1 and rigid.singular
    assert rigid.slack_mobility == {"J": 1, "K": 1, "L": 2, "M": 2}


def test_fig6_equivalent_linkage_of_surfaces_reproduces_deck_axes(rigid):
    assert rigid.equivalent_axes_error_in < 1e-4


def test_rigid_and_lower_pair_agree_velocity_and_force_status(rigid, lower):
    assert rigid.twist_difference < 1e-5
    assert rigid.forces.status == lower.forces.status == "infeasible"


def test_problem2_slack_path_moves_tibia(deck):
    sw, model, joint = k.slack_path(deck, step_deg=1.0, stop_deg=4.0)
    assert sw.q.shape[0] >= 3
    p0 = linkage.body_poses(model, sw.q[0])["A"][1]
    p2 = linkage.body_poses(model, sw.q[2])["A"][1]
    assert np.linalg.norm(p2 - p0) > 1e-5
    assert np.max(sw.residual_norm) < 1e-8


def test_eq2_flexible_model_F4_and_forces_grow_with_stiffness(deck):
    runs = k.stiffness_sweep(deck, (1e4, 1e5, 1e6))
    assert runs[0].grubler_spatial == 4
    assert all(r.status == "converged" for r in runs)
    rot = [r.tibia_rotation_deg for r in runs]
    assert rot[0] > rot[1] > rot[2]                   # configuration approaches the rigid design
    K = [abs(r.ligament_force["K"]) for r in runs]
    assert K[0] < K[1] < K[2]                         # ... but no finite rigid limit (shaky)
    slope = np.log10(K[2] / K[0]) / 2.0
    assert 0.2 < slope < 0.5                          # ~ k^(1/3)


def test_cli_json_keys():
    proc = subprocess.run([sys.executable, "-m", "arthrolab", "knee", "imp", "--json"], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    for key in ("links", "joints", "loops", "grubler_spatial", "mobility", "ligament_force",
                "contact_force", "removal_sequence", "joint_reactions", "status"):
        assert key in doc
    assert set(doc["ligament_force"]) == {"J", "K", "L", "M"}


@pytest.mark.parametrize("command", ["mobility", "statics"])
def test_deck_runs_unchanged_through_arthrolab(command):
    proc = subprocess.run([sys.executable, "-m", "arthrolab", command, DECK, "--json",
                           "--length-unit", "0.0254", "--force-unit", "4.4482216152605"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    doc = json.loads(proc.stdout)
    if command == "mobility":
        assert proc.returncode == 0 and doc["loops"] == 5 and doc["grubler_spatial"] == 0
    else:
        assert proc.returncode in (0, 1) and doc["status"] == "infeasible"


def test_example_script_runs():
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "imp_knee_force_analysis.py")],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "JT18" in proc.stdout


def test_flexible_model_rejects_bad_stiffness(deck):
    with pytest.raises(linkage.ModelError, match="stiffness must be positive"):
        k.flexible_linkage(deck, stiffness_lbf_per_in=-1.0)


def test_tension_only_flexible_model_ends_with_only_tensile_ligaments(deck):
    # the seed's removal rule, physically: compressed ligament springs go slack. Under the deck's
    # loads the PCL link M goes slack at every stiffness; J, K, L pull and both contacts push.
    runs = k.stiffness_sweep(deck, (1e4, 1e5, 1e6, 1e7, 1e8), tension_only=True)
    assert all(r.status == "converged" for r in runs)
    for r in runs:
        assert r.slack == ("M",)
        assert min(r.ligament_force[n] for n in ("J", "K", "L")) > 0
        assert min(r.contact_force.values()) > 0
    rot = [r.tibia_rotation_deg for r in runs]
    assert all(a > b for a, b in zip(rot, rot[1:]))              # approaches the rigid design position
    # the out-of-plane member L stays nearly constant (within 2 % over four decades of stiffness);
    # the in-plane set J, K, x0, x2 is the self-stress of the four coplanar lines, which the rigid
    # structure leaves indeterminate: it grows without bound
    L = [r.ligament_force["L"] for r in runs]
    assert max(L) / min(L) - 1.0 < 0.02
    assert runs[-1].ligament_force["K"] > 10 * runs[0].ligament_force["K"]


def test_flexible_sweep_converges_at_every_stiffness_by_continuation(deck):
    runs = k.stiffness_sweep(deck, (1e4, 1e5, 1e6, 1e7))
    assert [r.status for r in runs] == ["converged"] * 4 and all(r.slack == () for r in runs)
