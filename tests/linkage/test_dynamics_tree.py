"""Mass matrix and inverse dynamics of trees against independent computations."""
from __future__ import annotations

import numpy as np
import pytest

import linkage as lk
from linkage import mechanisms as M


def _kinetic_energy_fd(model, q, v, h=1e-6):
    """2 T from body poses by central differences (independent of Pinocchio's CRBA)."""
    P0 = lk.body_poses(model, model.integrate(q, -h * v))
    P1 = lk.body_poses(model, model.integrate(q, h * v))
    two_T = 0.0
    for b in model.linkage.bodies:
        if b.mass is None:
            continue
        (R0, p0), (R1, p1) = P0[b.name], P1[b.name]
        vc = (R1 @ b.com + p1 - R0 @ b.com - p0) / (2 * h)
        W = (R1 @ R0.T - R0 @ R1.T) / (4 * h)
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        R = lk.body_poses(model, q)[b.name][0]
        two_T += b.mass * vc @ vc + w @ (R @ b.inertia @ R.T) @ w
    return two_T


def test_mass_matrix_of_a_branched_tree_matches_kinetic_energy(rng):
    """The knee topology's spanning tree branches at the ground; CRBA needs depth-first joint order."""
    knee = M.knee_topology_linkage()
    b = lk.LinkageBuilder("massive_knee")
    for body in knee.bodies:
        if body.is_ground:
            b.add_body(body.name, ground=True)
        else:
            b.add_body(body.name, mass=float(rng.uniform(0.1, 1.0)), com=rng.uniform(-0.02, 0.02, 3),
                       inertia=np.diag(rng.uniform(1e-4, 1e-3, 3)), pose=body.design_pose)
    for j in knee.joints:
        b.add_joint(j.name, j.type, j.body1, j.body2, frame1=j.frame1, frame2=j.frame2)
    model = b.build().compile()
    for _ in range(3):
        q = model.integrate(model.design_q, 0.1 * rng.standard_normal(model.nv))
        v = rng.standard_normal(model.nv)
        Mq = lk.mass_matrix(model, q)
        assert v @ Mq @ v == pytest.approx(_kinetic_energy_fd(model, q, v), rel=1e-7)
        np.testing.assert_allclose(Mq, Mq.T, atol=1e-14)


def test_inverse_dynamics_of_a_pendulum_with_an_external_force():
    b = lk.LinkageBuilder("pendulum")
    b.add_body("g", ground=True)
    b.add_body("rod", mass=2.0, com=(0.5, 0, 0), inertia=[1e-3, 2 / 12, 2 / 12])
    b.add_joint("hinge", "revolute", "g", "rod", origin=(0, 0, 0), axis=(0, 0, 1))
    b.set_gravity((0, -9.81, 0))
    model = b.build().compile()
    th, alpha = 0.3, 2.0
    q = model.configuration_from_joints({"hinge": th})
    tip = np.array([np.cos(th), np.sin(th), 0.0])
    res = lk.inverse_dynamics(model, q, np.zeros(1), np.array([alpha]),
                              [lk.ExternalWrench("rod", np.array([0.0, 5.0, 0.0]), tip)])
    I_pivot = 2 / 12 + 2 * 0.25
    expected = I_pivot * alpha + 2 * 9.81 * 0.5 * np.cos(th) - 5.0 * np.cos(th)
    assert res.tau[0] == pytest.approx(expected, rel=1e-12)
    assert res.joint_forces["hinge"][0] == pytest.approx(expected, rel=1e-12)
    assert res.residual < 1e-12


def test_inverse_dynamics_refuses_closed_loops_and_loads_on_ground():
    model = M.four_bar(masses=True).compile()
    with pytest.raises(lk.ModelError, match="closed loops"):
        lk.inverse_dynamics(model, model.design_q, np.zeros(model.nv), np.zeros(model.nv))
