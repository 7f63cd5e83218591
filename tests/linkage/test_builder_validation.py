"""Build-time validation: every bad input raises a clear error naming the item."""
from __future__ import annotations

import numpy as np
import pytest

import linkage as lk


def _base() -> lk.LinkageBuilder:
    b = lk.LinkageBuilder("t")
    b.add_body("ground", ground=True)
    b.add_body("link")
    return b


def test_unknown_body_in_joint_lists_known_bodies():
    b = _base()
    with pytest.raises(lk.ModelError, match=r"unknown body 'lnk'.*\['ground', 'link'\]"):
        b.add_joint("J", "revolute", "ground", "lnk", origin=(0, 0, 0), axis=(0, 0, 1))


def test_duplicate_names():
    b = _base()
    with pytest.raises(lk.ModelError, match="duplicate body name 'link'"):
        b.add_body("link")
    b.add_joint("J", "revolute", "ground", "link", origin=(0, 0, 0), axis=(0, 0, 1))
    with pytest.raises(lk.ModelError, match="duplicate joint name 'J'"):
        b.add_joint("J", "revolute", "ground", "link", origin=(0, 0, 0), axis=(0, 0, 1))
    b.add_point("P", "link", (1, 0, 0))
    with pytest.raises(lk.ModelError, match="duplicate point name 'P'"):
        b.add_point("P", "link", (1, 0, 0))


def test_joint_joining_a_body_to_itself():
    with pytest.raises(lk.ModelError, match="joins body 'link' to itself"):
        _base().add_joint("J", "revolute", "link", "link", origin=(0, 0, 0), axis=(0, 0, 1))


def test_zero_length_and_parallel_axes():
    b = _base()
    with pytest.raises(lk.ModelError, match="zero-length axis"):
        b.add_joint("J", "revolute", "ground", "link", origin=(0, 0, 0), axis=(0, 0, 0))
    with pytest.raises(lk.ModelError, match="parallel"):
        b.add_joint("U", "universal", "ground", "link", origin=(0, 0, 0), axes=((0, 0, 1), (0, 0, 2)))
    with pytest.raises(lk.ModelError, match="perpendicular"):
        b.add_joint("U", "universal", "ground", "link", origin=(0, 0, 0), axes=((0, 0, 1), (0, 1, 1)))


def test_degenerate_three_point_frames():
    b = _base()
    with pytest.raises(lk.ModelError, match="coincides with the origin"):
        b.add_joint("J", "revolute", "ground", "link", frame=((0, 0, 0), (0, 0, 0), (1, 0, 0)))
    with pytest.raises(lk.ModelError, match="lies on the z axis"):
        b.add_joint("J", "revolute", "ground", "link", frame=((0, 0, 0), (0, 0, 1), (0, 0, 5)))
    f = lk.frame_from_three_points((1, 2, 3), (1, 2, 4), (2, 2, 3))
    np.testing.assert_allclose(f.rotation, np.eye(3))


def test_body_not_connected_to_ground():
    b = _base()
    b.add_body("floating")
    b.add_joint("J", "revolute", "ground", "link", origin=(0, 0, 0), axis=(0, 0, 1))
    with pytest.raises(lk.TopologyError, match=r"not connected to ground 'ground': \['floating'\]"):
        b.build()


def test_mass_and_inertia_checks():
    b = _base()
    with pytest.raises(lk.ModelError, match="mass must be positive"):
        b.add_body("m0", mass=0.0, inertia=[1, 1, 1])
    with pytest.raises(lk.ModelError, match="mass must be positive"):
        b.add_body("m1", mass=-2.0, inertia=[1, 1, 1])
    with pytest.raises(lk.ModelError, match="not positive definite"):
        b.add_body("m2", mass=1.0, inertia=[1, 1, 0])
    with pytest.raises(lk.ModelError, match="not symmetric"):
        b.add_body("m3", mass=1.0, inertia=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(lk.ModelError, match="needs an inertia"):
        b.add_body("m4", mass=1.0)


def test_screw_needs_a_pitch_and_no_ground():
    b = _base()
    with pytest.raises(lk.ModelError, match="non-zero pitch"):
        b.add_joint("H", "screw", "ground", "link", origin=(0, 0, 0), axis=(0, 0, 1))
    with pytest.raises(lk.ModelError, match="unknown joint type 'hinjge'"):
        b.add_joint("H", "hinjge", "ground", "link", origin=(0, 0, 0), axis=(0, 0, 1))
    nb = lk.LinkageBuilder("none")
    nb.add_body("a")
    with pytest.raises(lk.ModelError, match="no ground body"):
        nb.build()


def test_unknown_names_in_analyses():
    model = lk.mechanisms.four_bar().compile()
    with pytest.raises(lk.ModelError, match=r"unknown joint 'Z'; known: \['A', 'B', 'C', 'D'\]"):
        lk.close_loops(model, inputs={"Z": 0.1})
    with pytest.raises(lk.ModelError, match="has 1 variables, got 2"):
        lk.close_loops(model, inputs={"A": [0.1, 0.2]})
    with pytest.raises(lk.ModelError, match="non-finite"):
        lk.close_loops(model, inputs={"A": np.nan})
    with pytest.raises(lk.ModelError, match="shape"):
        lk.constraint_residual(model, np.zeros(2))
    with pytest.raises(lk.ModelError, match="non-finite"):
        lk.constraint_residual(model, np.full(model.nq, np.nan))


def test_frames_given_as_pin_se3_or_three_points_agree():
    import pinocchio as pin
    R = lk.frame_from_three_points((0.1, 0.2, 0.0), (0.1, 0.2, 1.0), (1.0, 0.2, 0.0)).rotation
    models = []
    for frame in (pin.SE3(R, np.array([0.1, 0.2, 0.0])), ((0.1, 0.2, 0.0), (0.1, 0.2, 1.0), (1.0, 0.2, 0.0))):
        b = _base()
        b.add_joint("J", "revolute", "ground", "link", frame1=frame, frame2=frame)
        models.append(b.build())
    np.testing.assert_allclose(models[0].joint("J").frame1.rotation, models[1].joint("J").frame1.rotation)
    np.testing.assert_allclose(models[0].joint("J").frame1.translation, models[1].joint("J").frame1.translation)
