"""Mobility of classic (and overconstrained) mechanisms: the count beside the true mobility."""
from __future__ import annotations

import numpy as np
import pytest

import linkage as lk
from linkage import mechanisms as M

# name: (builder, spatial count, planar count, instantaneous, finite, idle, singular)
EXPECTED = {
    "four_bar": (M.four_bar, -2, 1, 1, 1, 0, False),
    "slider_crank": (M.slider_crank, -2, 1, 1, 1, 0, False),
    "parallelogram_fifth_link": (M.parallelogram_with_fifth_link, -6, 0, 1, 1, 0, False),
    "bennett_4r": (M.bennett, -2, None, 1, 1, 0, False),
    "sarrus": (M.sarrus, 0, None, 1, 1, 0, False),
    "spherical_4r": (M.spherical_four_bar, -2, None, 1, 1, 0, False),
    "bricard_6r": (M.bricard_orthogonal, 0, None, 1, 1, 0, False),
    "folded_change_point_four_bar": (M.folded_four_bar, -2, 1, 2, 1, 0, True),
    "rssr": (M.rssr, 2, None, 2, 2, 1, False),
    "rsur": (M.rsur, 1, None, 1, 1, 0, False),
}


@pytest.mark.parametrize("name", list(EXPECTED))
def test_mobility_of_named_mechanisms(name):
    build, spatial, planar, inst, finite, idle, singular = EXPECTED[name]
    model = build().compile()
    q = lk.close_loops(model).raise_if_failed().q
    mob = lk.mobility(model, q)
    assert mob.grubler_spatial == spatial
    assert mob.grubler_planar == planar
    assert mob.mobility == inst
    assert mob.finite_mobility == finite
    assert mob.idle_freedoms == idle
    assert mob.singular is singular
    assert mob.redundant_constraints == model.n_constraints - mob.rank
    assert mob.closure_residual < 1e-10


def test_general_6r_is_rigid(rng):
    for _ in range(3):
        model = M.general_6r(rng).compile()
        mob = lk.mobility(model, lk.close_loops(model).raise_if_failed().q)
        assert (mob.grubler_spatial, mob.mobility, mob.finite_mobility) == (0, 0, 0)


def test_bennett_moves_along_a_one_parameter_path():
    """The Bennett 4R is mobile in finite motion: it closes along a 60-degree crank sweep."""
    model = M.bennett().compile()
    th0 = lk.joint_values(model, model.design_q)["R1"][0]
    res = lk.sweep(model, "R1", th0 + np.linspace(0.0, np.deg2rad(60.0), 31)).raise_if_failed()
    for q in res.q[::6]:
        assert lk.mobility(model, q).mobility == 1


def test_knee_topology_counts_seed003_fig7():
    """Seed 003 Fig 7/8: N = 14, J = 18, lambda = 5 loops, F = 0 (eq 1); one ligament slack: F = 1."""
    model = M.knee_topology_linkage().compile()
    topo = lk.topology(model)
    assert (topo.links, topo.joints, topo.loops) == (14, 18, 5)
    assert all(len(lp) >= 4 for lp in topo.loop_joints)
    mob = lk.mobility(model)
    assert (mob.grubler_spatial, mob.mobility, mob.finite_mobility) == (0, 0, 0)
    slack = lk.LinkageBuilder.from_linkage(M.knee_topology_linkage())
    slack.remove_body("ACL")
    mob1 = lk.mobility(slack.build().compile())
    assert (mob1.links, mob1.loops, mob1.grubler_spatial, mob1.mobility) == (13, 4, 1, 1)


def test_grubler_spring_variant_seed003_eq2():
    """Seed 003 eq 2 with N = 10, S = 4, G = 4, R = 10, U = 4 gives F = 4."""
    dofs = [3] * 4 + [1] * 10 + [2] * 4
    assert lk.grubler_kutzbach(10, dofs, springs=4) == 4
    assert lk.grubler_kutzbach(14, dofs) == 0   # eq 1


def test_topology_loops_are_fundamental_cycles():
    model = M.parallelogram_with_fifth_link().compile()
    topo = lk.topology(model)
    assert topo.loops == 2 == len(topo.loop_joints)
    assert set(topo.cut_joints) | set(topo.tree_joints) == {j.name for j in model.linkage.joints}
    for cut, loop in zip(topo.cut_joints, topo.loop_joints):
        assert cut in loop


def test_mobility_requires_a_closed_configuration():
    model = M.bricard_orthogonal().compile()
    with pytest.raises(lk.ClosureError, match="needs a closed configuration"):
        lk.mobility(model, model.design_q)
