"""IMP's equivalent linkage of a higher pair (seed 003 Figs 4-6): at one configuration, replace a
point contact by lower pairs through the centres of principal curvature, so that velocities,
accelerations and static forces are those of the higher pair there.

Surfaces (3D): four links and five revolutes: on body 1 a revolute at the centre of each of its
principal radii (axis normal to the plane of that radius, i.e. along the other principal
direction), a revolute along the common normal, then the same two for body 2. Planar curves
(2D): one link between the two centres of curvature (two revolutes normal to the plane).
A zero curvature (plane, straight line) puts the centre at infinity: that revolute becomes a
prismatic joint along the principal direction (sliding along the trace of the radius).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .compiled import Model, PairRecord
from .constraints import body_poses, contact_parameters
from .exceptions import ModelError
from .model import HigherPair, Linkage, LinkageBuilder
from .spatial import Pose
from .surfaces import principal_curvatures

FloatArray = NDArray[np.float64]

_FLAT = 1e-9   # |curvature| [1/m] below which the centre of curvature is at infinity


def _world_geometry(model: Model, q: FloatArray, name: str
                    ) -> tuple[PairRecord, HigherPair, FloatArray, FloatArray, FloatArray, FloatArray,
                               FloatArray, FloatArray, FloatArray, FloatArray]:
    """Of pair ``name`` at q, in world axes: its record and pair, the contact point on surface 1,
    both outward normals, principal curvatures and directions of surface 1 then of surface 2,
    and the z axis of surface 1's frame (the plane normal of planar curves)."""
    rec = next((r for r in model.pair_records if r.name == name), None)
    if rec is None:
        raise ModelError(f"unknown higher pair {name!r}; known: {[r.name for r in model.pair_records]}")
    hp = rec.pair
    k = int(hp.surface1.n_params)
    s1, s2 = q[rec.iq:rec.iq + k], q[rec.iq + k:rec.iq + 2 * k]
    e1, e2 = hp.surface1.evaluate(s1), hp.surface2.evaluate(s2)
    p, R = model.tree.frame_poses(q, [rec.frame1, rec.frame2])
    C = R[0] @ e1.r + p[0]
    n_out1 = hp.surface1.outward * (R[0] @ e1.nu) / np.linalg.norm(e1.nu)
    n_out2 = hp.surface2.outward * (R[1] @ e2.nu) / np.linalg.norm(e2.nu)
    k1, d1 = principal_curvatures(e1, hp.surface1.outward)
    k2, d2 = principal_curvatures(e2, hp.surface2.outward)
    return rec, hp, C, n_out1, n_out2, k1, R[0] @ d1, k2, R[1] @ d2, R[0][:, 2]


def equivalent_linkage(model: Model, q: FloatArray, pair: str) -> tuple[Linkage, FloatArray]:
    """The linkage with higher pair ``pair`` replaced by its equivalent lower-pair chain at the
    configuration ``q`` (which should satisfy the closure), and the configuration of the new
    model that reproduces q (bodies at their current poses).

    Returns
    -------
    (Linkage, ndarray)
        New joints are named ``{pair}_J1`` ... and new massless links ``{pair}_L1`` ...
    """
    q = model.check_configuration(q)
    rec, hp, C, n1, n2, k1, d1, k2, d2, plane_normal = _world_geometry(model, q, pair)
    poses = body_poses(model, q)
    old = model.linkage
    b = LinkageBuilder(f"{old.name}_equivalent_{pair}")
    for body in old.bodies:
        R, p = poses[body.name]
        b.add_body(body.name, mass=body.mass, com=body.com,
                   inertia=None if body.mass is None else body.inertia, pose=Pose(R, p), ground=body.is_ground)
    for j in old.joints:
        b.add_joint(j.name, j.type, j.body1, j.body2, frame1=j.frame1, frame2=j.frame2,
                    pitch=j.pitch if j.pitch else None, input=j.name in old.inputs)
    for pt in old.points:
        b.add_point(pt.name, pt.body, pt.position)
    for e in old.elements:
        b.add_element(e)
    if any(g != 0 for g in old.gravity):
        b.set_gravity(old.gravity)
    params = contact_parameters(model, q)
    for other in old.higher_pairs:
        if other.name == pair:
            continue
        s1, s2 = params[other.name]
        b.add_higher_pair(other.name, other.body1, other.surface1, other.body2, other.surface2,
                          frame1=other.frame1, frame2=other.frame2, params1=s1, params2=s2)
    chain: list[tuple[str, FloatArray, FloatArray]] = []   # (type, origin, axis)

    def curvature_joint(kappa: float, n_out: FloatArray, radius_dir: FloatArray, axis_dir: FloatArray) -> None:
        # centre of curvature C - n_out / kappa (independent of the outward sign convention)
        if abs(kappa) < _FLAT:
            chain.append(("prismatic", C, radius_dir))
        else:
            chain.append(("revolute", C - n_out / kappa, axis_dir))

    if hp.planar:
        # 2D: the link along the normal between the two centres of curvature
        curvature_joint(float(k1[0]), n1, d1[:, 0], plane_normal)
        curvature_joint(float(k2[0]), n2, d2[:, 0], plane_normal)
    else:
        curvature_joint(float(k1[0]), n1, d1[:, 0], d1[:, 1])
        curvature_joint(float(k1[1]), n1, d1[:, 1], d1[:, 0])
        chain.append(("revolute", C, n1))
        curvature_joint(float(k2[0]), n2, d2[:, 0], d2[:, 1])
        curvature_joint(float(k2[1]), n2, d2[:, 1], d2[:, 0])
    links = [f"{pair}_L{i + 1}" for i in range(len(chain) - 1)]
    for ln in links:
        b.add_body(ln)
    bodies = [hp.body1] + links + [hp.body2]
    for i, (jt, origin, axis) in enumerate(chain):
        b.add_joint(f"{pair}_J{i + 1}", jt, bodies[i], bodies[i + 1], origin=origin, axis=axis)
    linkage = b.build()
    return linkage, linkage.compile().design_q


__all__ = ["equivalent_linkage"]
