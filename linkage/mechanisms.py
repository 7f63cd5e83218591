"""A catalogue of classic mechanisms, built with :class:`LinkageBuilder` (used by tests,
examples and the demo). Lengths in metres, angles in radians."""
from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from .forces import PointForce, PointSpring
from .model import Linkage, LinkageBuilder
from .spatial import Pose, rot_x, rot_z

FloatArray = NDArray[np.float64]


def four_bar_positions(a: float, b: float, c: float, d: float, crank: float, branch: int = 1
                       ) -> tuple[FloatArray, FloatArray]:
    """Planar four-bar in closed form: ground pivots A = (0, 0), D = (d, 0); crank AB = a,
    coupler BC = b, rocker DC = c. Returns B and C for crank angle ``crank`` [rad]
    (``branch`` +1 / -1 picks the assembly: C left / right of the line BD)."""
    B = np.array([a * np.cos(crank), a * np.sin(crank)])
    D = np.array([d, 0.0])
    BD = D - B
    L = np.linalg.norm(BD)
    if L > b + c or L < abs(b - c):
        raise ValueError("four-bar cannot be assembled at this crank angle")
    x = (b * b - c * c + L * L) / (2.0 * L)
    h = np.sqrt(max(float(b * b - x * x), 0.0))
    u = BD / L
    n = np.array([-u[1], u[0]])
    C = B + x * u + branch * h * n
    return B, C


def freudenstein_output(a: float, b: float, c: float, d: float, crank: float, branch: int = 1) -> float:
    """Rocker angle [rad] (angle of DC from +x) of the planar four-bar by Freudenstein's
    equation K1 cos(psi) - K2 cos(theta) + K3 = cos(theta - psi), solved in closed form."""
    K1, K2, K3 = d / a, d / c, (a * a - b * b + c * c + d * d) / (2.0 * a * c)
    th = crank
    A = np.cos(th) - K1 - K2 * np.cos(th) + K3
    B = -2.0 * np.sin(th)
    C = K1 - (K2 + 1.0) * np.cos(th) + K3
    disc = B * B - 4.0 * A * C
    if disc < 0:
        raise ValueError("four-bar cannot be assembled at this crank angle")
    t = (-B - branch * np.sqrt(disc)) / (2.0 * A)
    return float(2.0 * np.arctan(t))


def four_bar(a: float = 0.15, b: float = 0.45, c: float = 0.35, d: float = 0.50, crank: float = 0.6,
             branch: int = 1, masses: bool = False, name: str = "four_bar") -> Linkage:
    """Planar four-bar in the x-y plane (pins along z): joints A (ground-crank, input; its
    variable is the crank angle from +X), B, C, D (rocker-ground; its variable is minus the rocker
    angle of DC from +X). Bodies' design poses follow the closed-form assembly at ``crank``; every
    body frame is global-parallel at its first pivot. ``masses`` gives each link a uniform slender
    rod of 1 kg/m."""
    B, C = four_bar_positions(a, b, c, d, crank, branch)
    A, D = np.zeros(2), np.array([d, 0.0])
    z = (0.0, 0.0, 1.0)

    def p3(v: FloatArray) -> tuple[float, float, float]:
        return (float(v[0]), float(v[1]), 0.0)

    bld = LinkageBuilder(name)
    bld.add_body("ground", ground=True)
    for body, (P, Q), L in (("crank", (A, B), a), ("coupler", (B, C), b), ("rocker", (D, C), c)):
        pose = Pose(np.eye(3), np.array(p3(P)))
        if masses:
            m = 1.0 * L
            u = np.array(p3((Q - P) / L))
            I_axis = 1e-6 * m  # thin rod: tiny inertia about its own axis
            I_perp = m * L * L / 12.0
            bld.add_body(body, pose=pose, mass=m, com=0.5 * L * u,
                         inertia=I_perp * np.eye(3) + (I_axis - I_perp) * np.outer(u, u))
        else:
            bld.add_body(body, pose=pose)
    psi = float(np.arctan2(C[1] - D[1], C[0] - D[0]))
    # IMP-style frames: A's ground frame along +X and crank frame along AB, so that A is the
    # crank angle; D's rocker frame along DC and ground frame along +X, so that D = -rocker angle.
    bld.add_joint("A", "revolute", "ground", "crank", frame1=Pose.identity(),
                  frame2=Pose(rot_z(crank), np.zeros(3)), input=True)
    bld.add_joint("B", "revolute", "crank", "coupler", origin=p3(B), axis=z)
    bld.add_joint("C", "revolute", "coupler", "rocker", origin=p3(C), axis=z)
    bld.add_joint("D", "revolute", "rocker", "ground", frame1=Pose(rot_z(psi), np.zeros(3)),
                  frame2=Pose(np.eye(3), np.array(p3(D))))
    bld.add_point("coupler_point", "coupler", p3(B + 0.5 * (C - B) + 0.3 * np.array([-(C - B)[1], (C - B)[0]])),
                  coordinates="global")
    return bld.build()


def slider_crank(r: float = 0.1, l: float = 0.3, offset: float = 0.0, crank: float = 0.5,
                 name: str = "slider_crank") -> Linkage:
    """In-line (or offset) slider-crank in the x-y plane: crank r, rod l, slider on y = offset
    sliding along x. Joints: A (ground-crank, input; variable = crank angle), B, C (rod-slider),
    P (slider-ground, prismatic; variable = minus the slider position x)."""
    B = np.array([r * np.cos(crank), r * np.sin(crank)])
    xC = B[0] + np.sqrt(l * l - (offset - B[1]) ** 2)
    C = np.array([xC, offset])
    z = (0.0, 0.0, 1.0)
    bld = LinkageBuilder(name)
    bld.add_body("ground", ground=True)
    bld.add_body("crank")
    bld.add_body("rod", pose=Pose(np.eye(3), np.array([B[0], B[1], 0.0])))
    bld.add_body("slider", pose=Pose(np.eye(3), np.array([C[0], C[1], 0.0])))
    bld.add_joint("A", "revolute", "ground", "crank", frame1=Pose.identity(),
                  frame2=Pose(rot_z(crank), np.zeros(3)), input=True)
    bld.add_joint("B", "revolute", "crank", "rod", origin=(B[0], B[1], 0), axis=z)
    bld.add_joint("C", "revolute", "rod", "slider", origin=(C[0], C[1], 0), axis=z)
    # slide along +X; the ground-side frame sits at x = 0, so P = -(slider position)
    R_x = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # z axis along +X
    bld.add_joint("P", "prismatic", "slider", "ground", frame1=Pose(R_x, np.zeros(3)),
                  frame2=Pose(R_x, np.array([0.0, offset, 0.0])))
    return bld.build()


def slider_position(r: float, l: float, offset: float, crank: float) -> float:
    """Closed-form slider position x [m] of :func:`slider_crank`."""
    return float(r * np.cos(crank) + np.sqrt(l * l - (offset - r * np.sin(crank)) ** 2))


def parallelogram_with_fifth_link(a: float = 0.2, d: float = 0.5, crank: float = 1.0,
                                  name: str = "parallelogram5") -> Linkage:
    """Parallelogram four-bar (cranks a, ground and coupler d) with a redundant fifth link of
    length a, parallel to the cranks, pinned to ground at d/2 and to the coupler at d/2."""
    e = np.array([np.cos(crank), np.sin(crank), 0.0]) * a
    z = (0.0, 0.0, 1.0)
    bld = LinkageBuilder(name)
    bld.add_body("ground", ground=True)
    for n in ("crank1", "crank2", "link5", "coupler"):
        bld.add_body(n)
    A, D, E = np.zeros(3), np.array([d, 0, 0]), np.array([d / 2, 0, 0])
    bld.add_joint("A", "revolute", "ground", "crank1", origin=A, axis=z, input=True)
    bld.add_joint("B", "revolute", "crank1", "coupler", origin=A + e, axis=z)
    bld.add_joint("C", "revolute", "coupler", "crank2", origin=D + e, axis=z)
    bld.add_joint("D", "revolute", "crank2", "ground", origin=D, axis=z)
    bld.add_joint("E", "revolute", "ground", "link5", origin=E, axis=z)
    bld.add_joint("F", "revolute", "link5", "coupler", origin=E + e, axis=z)
    return bld.build()


def rssr(name: str = "rssr") -> Linkage:
    """Spatial RSSR: crank about z at the origin, rocker about x at (0, 0.1, 0.3) (the geometry
    of PINOCCHIO_NOTES section 4), coupler between two spherical joints (it has an idle spin)."""
    a_len, c_len, phi0 = 0.05, 0.25, np.deg2rad(315.0)
    A = np.zeros(3)
    B = np.array([a_len, 0, 0])
    D = np.array([0.0, 0.1, 0.3])
    C = D + c_len * np.array([0, np.cos(phi0), np.sin(phi0)])
    bld = LinkageBuilder(name)
    bld.add_body("ground", ground=True)
    for n in ("crank", "coupler", "rocker"):
        bld.add_body(n)
    bld.add_joint("A", "revolute", "ground", "crank", origin=A, axis=(0, 0, 1), input=True)
    bld.add_joint("B", "spheric", "crank", "coupler", origin=B)
    bld.add_joint("C", "spheric", "coupler", "rocker", origin=C)
    bld.add_joint("D", "revolute", "rocker", "ground", origin=D, axis=(1, 0, 0))
    return bld.build()


def rsur(name: str = "rsur") -> Linkage:
    """Spatial RSUR (PINOCCHIO_NOTES section 4): as :func:`rssr` with the coupler-rocker joint a
    universal joint (pins: rocker axis x fixed in the rocker side, and the coupler's y)."""
    a_len, c_len, phi0 = 0.05, 0.25, np.deg2rad(315.0)
    B = np.array([a_len, 0, 0])
    D = np.array([0.0, 0.1, 0.3])
    C = D + c_len * np.array([0, np.cos(phi0), np.sin(phi0)])
    bld = LinkageBuilder(name)
    bld.add_body("ground", ground=True)
    for n in ("crank", "coupler", "rocker"):
        bld.add_body(n)
    bld.add_joint("A", "revolute", "ground", "crank", origin=(0, 0, 0), axis=(0, 0, 1), input=True)
    bld.add_joint("B", "spheric", "crank", "coupler", origin=B)
    cb = (B - C) / np.linalg.norm(B - C)
    second = np.cross(cb, (1.0, 0.0, 0.0))
    bld.add_joint("C", "universal", "rocker", "coupler", origin=C, axes=((1.0, 0.0, 0.0), second))
    bld.add_joint("D", "revolute", "rocker", "ground", origin=D, axis=(1, 0, 0))
    return bld.build()


def spherical_four_bar(alphas: Sequence[float] = (np.deg2rad(30), np.deg2rad(70), np.deg2rad(50), np.deg2rad(80)),
                       name: str = "spherical_4r") -> Linkage:
    """Spherical 4R: four revolute axes through the origin. ``alphas`` are the arc lengths of
    crank, coupler, rocker and ground [rad]. Assembled numerically at a crank angle of 60 deg:
    the design poses are approximate and :func:`close_loops` finishes the assembly."""
    a1, a2, a3, a4 = alphas
    # ground axes: u_A = z, u_D in the x-z plane at angle a4 from z
    uA = np.array([0.0, 0.0, 1.0])
    uD = np.array([np.sin(a4), 0.0, np.cos(a4)])
    th = np.deg2rad(60.0)
    uB = np.array([np.sin(a1) * np.cos(th), np.sin(a1) * np.sin(th), np.cos(a1)])
    # uC: angle a2 from uB and a3 from uD (solve on the unit sphere)
    best = None
    for phi in np.linspace(0, 2 * np.pi, 3601):
        cand = np.cos(a3) * uD + np.sin(a3) * (np.cos(phi) * np.array([np.cos(a4), 0, -np.sin(a4)])
                                               + np.sin(phi) * np.array([0.0, 1.0, 0.0]))
        err = abs(cand @ uB - np.cos(a2))
        if best is None or err < best[0]:
            best = (err, cand)
    uC = best[1]  # type: ignore[index]
    bld = LinkageBuilder(name)
    bld.add_body("ground", ground=True)
    for n in ("crank", "coupler", "rocker"):
        bld.add_body(n)
    o = (0.0, 0.0, 0.0)
    bld.add_joint("A", "revolute", "ground", "crank", origin=o, axis=uA, input=True)
    bld.add_joint("B", "revolute", "crank", "coupler", origin=o, axis=uB)
    bld.add_joint("C", "revolute", "coupler", "rocker", origin=o, axis=uC)
    bld.add_joint("D", "revolute", "rocker", "ground", origin=o, axis=uD)
    bld.metadata["scale_points"] = True
    return bld.build()


def dh_transform(a: float, alpha: float, d: float, theta: float) -> Pose:
    """Denavit-Hartenberg step Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    R = rot_z(theta) @ rot_x(alpha)
    p = rot_z(theta) @ np.array([a, 0.0, d])
    return Pose(R, p)


def dh_loop(links: Sequence[tuple[float, float, float]], thetas: Sequence[float], name: str,
            close_exactly: bool = False) -> Linkage:
    """Closed loop of n revolutes from Denavit-Hartenberg data.

    Joint k (k = 1..n) joins link k-1 to link k (link 0 = link n = ground) about z of Z_k, with
    Z_1 = identity and Z_{k+1} = Z_k Rz(theta_k) G_k, G_k = Tz(d_k) Tx(a_k) Rx(alpha_k) for
    ``links[k-1] = (a_k, alpha_k, d_k)`` [m, rad, m]. Body k's frame is Z_k Rz(theta_k), so the
    design value of joint k is theta_k. The ground-side frame of joint n is G_n^-1 (the loop closes
    where the DH chain returns to Z_1); with ``close_exactly`` it is instead the pose that the chain
    reaches at ``thetas`` (links[n-1] is then ignored), so the design position is closed.
    """
    n = len(thetas)
    if len(links) != n:
        raise ValueError("dh_loop: need one (a, alpha, d) per link, ground (link n) included")
    G = [dh_transform(a, al, d, 0.0) for (a, al, d) in links]
    Z = Pose.identity()
    B: list[Pose] = []
    for k in range(n):
        B.append(Z * Pose(rot_z(thetas[k]), np.zeros(3)))
        Z = B[-1] * G[k]
    bld = LinkageBuilder(name)
    bld.add_body("ground", ground=True)
    for k in range(1, n):
        bld.add_body(f"L{k}", pose=B[k - 1])
    ident = Pose.identity()
    bld.add_joint("R1", "revolute", "ground", "L1", frame1=ident, frame2=ident, input=True)
    for k in range(2, n):
        bld.add_joint(f"R{k}", "revolute", f"L{k - 1}", f"L{k}", frame1=G[k - 2], frame2=ident)
    ground_frame = B[n - 1] if close_exactly else G[n - 1].inverse()
    bld.add_joint(f"R{n}", "revolute", f"L{n - 1}", "ground", frame1=G[n - 2],
                  frame2=ground_frame)
    return bld.build()


def bennett(a: float = 0.3, b: float = 0.4, alpha: float = np.deg2rad(40.0), theta1: float = 1.0,
            name: str = "bennett") -> Linkage:
    """Bennett 4R: a1 = a3 = a, a2 = a4 = b, twists alpha1 = alpha3 = alpha, alpha2 = alpha4 = beta
    with sin(alpha)/a = sin(beta)/b, zero offsets. The design angles follow the Bennett relation
    tan(th1/2) tan(th2/2) = sin((beta + alpha)/2) / sin((beta - alpha)/2), th3 = -th1... up to the
    sign convention; the model is closed by :func:`close_loops` from them."""
    beta = float(np.arcsin(np.clip(b * np.sin(alpha) / a, -1.0, 1.0)))
    t2 = 2.0 * np.arctan(np.sin((beta + alpha) / 2.0) / np.sin((beta - alpha) / 2.0) / np.tan(theta1 / 2.0))
    links = [(a, alpha, 0.0), (b, beta, 0.0), (a, alpha, 0.0), (b, beta, 0.0)]
    return dh_loop(links, [theta1, t2, 2 * np.pi - theta1, 2 * np.pi - t2], name)


def sarrus(h: float = 0.3, w: float = 0.2, name: str = "sarrus") -> Linkage:
    """Sarrus linkage: a top plate joined to the ground plate by two limbs of three parallel
    revolutes each (limb A axes along x, limb B axes along y). Mobility 1 (pure translation along
    z) although the spatial count gives 0."""
    bld = LinkageBuilder(name)
    bld.add_body("ground", ground=True)
    for n in ("A1", "A2", "B1", "B2", "top"):
        bld.add_body(n)
    zt = 2.0 * h * np.sin(np.deg2rad(60.0))
    xa = h * np.cos(np.deg2rad(60.0))
    # limb A in the y-z plane at x = 0 side: pins along x
    bld.add_joint("A1", "revolute", "ground", "A1", origin=(0.0, -w, 0.0), axis=(1, 0, 0), input=True)
    bld.add_joint("A2", "revolute", "A1", "A2", origin=(0.0, -w - xa, zt / 2), axis=(1, 0, 0))
    bld.add_joint("A3", "revolute", "A2", "top", origin=(0.0, -w, zt), axis=(1, 0, 0))
    bld.add_joint("B1", "revolute", "ground", "B1", origin=(w, 0.0, 0.0), axis=(0, 1, 0))
    bld.add_joint("B2", "revolute", "B1", "B2", origin=(w + xa, 0.0, zt / 2), axis=(0, 1, 0))
    bld.add_joint("B3", "revolute", "B2", "top", origin=(w, 0.0, zt), axis=(0, 1, 0))
    return bld.build()


def bricard_orthogonal(a: float = 0.3, theta: float = 1.2, name: str = "bricard6r") -> Linkage:
    """Orthogonal Bricard 6R: all link lengths a, twists alternating +90 / -90 deg, zero
    offsets (a line-symmetric Bricard linkage, mobility 1 where the count gives 0). Design angles
    are a symmetric guess; :func:`close_loops` finishes the assembly."""
    links = [(a, (-1) ** k * np.pi / 2.0, 0.0) for k in range(6)]
    return dh_loop(links, [theta, -theta, theta, -theta, theta, -theta], name)


def general_6r(rng: np.random.Generator, name: str = "general6r") -> Linkage:
    """A general (random, seeded by ``rng``) 6R loop, closed at its design position: rigid."""
    links = [(float(rng.uniform(0.1, 0.4)), float(rng.uniform(0.3, 1.4)), float(rng.uniform(-0.2, 0.2)))
             for _ in range(6)]
    thetas = rng.uniform(-np.pi, np.pi, 6)
    return dh_loop(links, list(thetas), name, close_exactly=True)


def folded_four_bar(name: str = "folded_four_bar") -> Linkage:
    """Planar four-bar with a = c = 1, b = d = 2 (a parallelogram / kite family) at its
    change point: crank along the ground, all four pivots collinear (A, B, D, C on the x axis).
    Instantaneous mobility 2, finite mobility 1."""
    bld = LinkageBuilder(name)
    bld.add_body("ground", ground=True)
    for n in ("crank", "coupler", "rocker"):
        bld.add_body(n)
    z = (0.0, 0.0, 1.0)
    bld.add_joint("A", "revolute", "ground", "crank", origin=(0, 0, 0), axis=z, input=True)
    bld.add_joint("B", "revolute", "crank", "coupler", origin=(1, 0, 0), axis=z)
    bld.add_joint("C", "revolute", "coupler", "rocker", origin=(3, 0, 0), axis=z)
    bld.add_joint("D", "revolute", "rocker", "ground", origin=(2, 0, 0), axis=z)
    return bld.build()


__all__ = ["four_bar", "four_bar_positions", "freudenstein_output", "slider_crank", "slider_position",
           "parallelogram_with_fifth_link", "rssr", "rsur", "spherical_four_bar", "dh_transform",
           "dh_loop", "bennett", "sarrus", "bricard_orthogonal", "general_6r", "folded_four_bar",
           "knee_topology_linkage", "flexible_knee_linkage"]


def knee_topology_linkage(slack_ligament_spheric: bool = False, name: str = "knee_topology") -> Linkage:
    """A 14-link, 18-joint, 5-loop spatial linkage with the topology of the seed 003 lower-pair
    knee model (Fig 7): femur (ground) and tibia joined by two equivalent linkages of 4 links and
    5 revolutes each (axes through the centres of principal curvature, one along the common
    normal) and by four ligament links, each with a spherical joint on one bone and a universal
    joint on the other (N = 14, G = 4, R = 10, U = 4, F = 0). The geometry is synthetic (knee
    sized, metres); the seed's own data live in ``knee_models``. With
    ``slack_ligament_spheric`` the universal joint of the first ligament becomes spherical
    (F = 1, plus the idle spin of that ligament link)."""
    bld = LinkageBuilder(name)
    bld.add_body("femur", ground=True)
    bld.add_body("tibia")
    x_axis, y_axis, z_axis = np.eye(3)
    for side, yc in (("med", -0.022), ("lat", 0.022)):
        C = np.array([0.0, yc, 0.0])          # contact point
        R1, R1p, R2, R2p = 0.030, 0.022, 0.060, 0.045   # principal radii (femur convex, tibia flat-ish)
        centres = [C + R1 * z_axis, C + R1p * z_axis, C, C - R2 * z_axis, C - R2p * z_axis]
        axes = [y_axis, x_axis, z_axis, y_axis, x_axis]
        links = [f"{side}{k}" for k in range(1, 5)]
        for ln in links:
            bld.add_body(ln)
        chain = ["femur"] + links + ["tibia"]
        for k in range(5):
            bld.add_joint(f"{side}_R{k + 1}", "revolute", chain[k], chain[k + 1], origin=centres[k],
                          axis=axes[k], input=(side == "med" and k == 0))
    ligaments = {  # femoral attachment (S), tibial attachment (U)
        "ACL": ((0.005, 0.008, 0.015), (0.012, -0.004, -0.020)),
        "PCL": ((-0.004, -0.006, 0.018), (-0.020, 0.002, -0.018)),
        "MCL": ((0.000, -0.045, 0.020), (0.005, -0.040, -0.055)),
        "LCL": ((-0.005, 0.045, 0.018), (-0.010, 0.040, -0.050)),
    }
    for k, (lig, (pf, pt)) in enumerate(ligaments.items()):
        bld.add_body(lig)
        pf_, pt_ = np.array(pf), np.array(pt)
        bld.add_joint(f"{lig}_S", "spheric", "femur", lig, origin=pf_)
        d = (pf_ - pt_) / np.linalg.norm(pf_ - pt_)
        a1 = np.cross(d, x_axis)
        a1 /= np.linalg.norm(a1)
        a2 = np.cross(d, a1)
        if slack_ligament_spheric and k == 0:
            bld.add_joint(f"{lig}_U", "spheric", "tibia", lig, origin=pt_)
        else:
            bld.add_joint(f"{lig}_U", "universal", "tibia", lig, origin=pt_, axes=(a1, a2))
    return bld.build()


def flexible_knee_linkage(stiffness_N_m: float = 2.0e4, slack_ratio: float = 0.97, load_N: float = 30.0,
                          name: str = "flexible_knee") -> Linkage:
    """The seed 003 flexible-ligament knee shape: :func:`knee_topology_linkage` with its four
    ligament links replaced by linear springs (``stiffness_N_m`` [N/m], slack length
    ``slack_ratio`` times the design length) and a point load of ``load_N`` [N] on the tibia,
    0.1 m below the femoral origin, along (1, 0.2, 0). Counting the springs as links (seed 003
    eq 2) this is the 14-link, 5-loop linkage; as built: 10 bodies, 1 loop, 4 free coordinates
    (the spring-restrained equilibrium benchmark and the backend tests)."""
    knee = knee_topology_linkage(name=name)
    bld = LinkageBuilder.from_linkage(knee)
    for lig in ("ACL", "PCL", "MCL", "LCL"):
        jS, jU = knee.joint(lig + "_S"), knee.joint(lig + "_U")
        pf = knee.body(jS.body1).design_pose.act(jS.frame1.translation)
        pt = knee.body(jU.body1).design_pose.act(jU.frame1.translation)
        bld.remove_body(lig)
        bld.add_point(lig + "_f", "femur", pf)
        bld.add_point(lig + "_t", "tibia", pt)
        bld.add_element(PointSpring(lig, lig + "_f", lig + "_t", stiffness_N_m,
                                    slack_ratio * float(np.linalg.norm(pf - pt))))
    bld.add_point("T0", "tibia", (0.0, 0.0, -0.1))
    bld.add_element(PointForce("load", "T0", load_N, direction=(1.0, 0.2, 0.0)))
    return bld.build()
