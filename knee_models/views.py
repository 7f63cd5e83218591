"""Pages of the knee models (:func:`linkage.view`): the drawing data of each knee and one function
per kind of result.

* 2D dynamic knee (Engin-Moeinzadeh): femoral and tibial profiles (the contact curves, drawn by
  the view from the higher pair), schematic bone outlines around them, the four ligaments coloured
  by tension (slack dashed), the contact point with its normal, and per frame the flexion, the
  contact force and the ligament forces.
* IMP knee of seed 003: its ten lower pairs and the four ligaments as tension-only springs, at the
  design position and at the flexible equilibrium under the deck's loads.
* 3D dynamic knee (seed 002 on Engin's two-body model): the femoral condyle surfaces and the tibial
  plateaus as meshes in their bones, over the contact parameters the run used and a margin, the
  ligament bundles coloured by tension (slack dashed), both contact points with their normals, and
  per frame the time, flexion, contact force (or "open") per condyle and the ACL's force.

The bone outlines are schematic (a shaft of constant width joined to the profile ends): they show
which side is which, they are not anatomical data and no analysis uses them.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import linkage as lk
from linkage.views import BodyShape, Drawing, Mesh, Polyline, ViewResult, surface_mesh

from . import engin_2d, pulse_2d

if TYPE_CHECKING:
    from . import knee_3d

#: Schematic shaft half-width [m] and length [m] of the 2D bone outlines (drawing only).
SHAFT_HALF_WIDTH_M = 0.014
FEMUR_SHAFT_TOP_M = 0.30
TIBIA_SHAFT_BOTTOM_M = -0.27
#: How far [m] the 3D knee's surface patches reach beyond the contact parameters a run used.
SURFACE_MARGIN_M = 0.006
#: Grid points per parameter of each 3D surface patch.
SURFACE_GRID_POINTS = 15
CONDYLE_COLOR = "#b8a27a"
PLATEAU_COLOR = "#5b8fc7"


def engin_2d_drawing() -> Drawing:
    """Bone outlines of the 2D knee in body coordinates: femur (ground, y proximal) above its
    profile, tibia (frame at the centre of mass, y proximal) below its plateau."""
    def f(x: float) -> float:
        return engin_2d.FEMUR_CURVE.derivatives(x)[0]

    def g(u: float) -> float:
        return engin_2d.TIBIA_CURVE.derivatives(u)[0]
    x_post, x_ant = engin_2d.FEMUR_DOMAIN_M
    fx = float(np.mean([x_post, x_ant]))
    w = SHAFT_HALF_WIDTH_M
    femur = np.array([[x_post, -f(x_post)], [fx - 1.6 * w, 0.07], [fx - w, FEMUR_SHAFT_TOP_M],
                      [fx + w, FEMUR_SHAFT_TOP_M], [fx + 1.6 * w, 0.07], [x_ant, -f(x_ant)]])
    u0, u1 = engin_2d.TIBIA_DOMAIN_M
    tibia = np.array([[u0, g(u0)], [-1.2 * w, 0.09], [-w, TIBIA_SHAFT_BOTTOM_M], [w, TIBIA_SHAFT_BOTTOM_M],
                      [1.2 * w, 0.09], [u1, g(u1)]])
    return Drawing({"femur": BodyShape(polylines=(Polyline(femur, name="bone outline (schematic)", color="#8c8c8c",
                                                           width=1.5),), replaces_outline=True),
                    "tibia": BodyShape(polylines=(Polyline(tibia, name="bone outline (schematic)", color="#8c8c8c",
                                                           width=1.5),), replaces_outline=True)},
                   notes=("bone outlines are schematic; the femoral and tibial profiles are the model's contact curves",))


def pulse_page(resp: pulse_2d.PulseResponse, path: str | Path, *, gif: str | Path | None = None,
               max_frames: int = 400) -> ViewResult:
    """Page of a 2D-knee pulse response (:func:`knee_models.pulse_2d.pulse_response`).

    Parameters
    ----------
    resp : PulseResponse
        Must carry its simulation (``resp.simulation``), as every response built by
        :func:`~knee_models.pulse_2d.response_from_result` does.
    path : str or Path
        The page (``*.html``).
    gif : str or Path, optional
        Also an animation (``*.gif`` / ``*.mp4``).
    max_frames : int

    Returns
    -------
    linkage.ViewResult

    Raises
    ------
    linkage.ModelError
        A response without its simulation.
    """
    title = (f"2D knee ({resp.setup}): {resp.shape} pulse {resp.amplitude_N:g} N, {resp.duration_s:g} s "
             f"({resp.method}/{resp.integrator}, dt {resp.dt_s:g} s)")
    return _run_page(resp, "pulse response", path, title, {"flexion": (resp.flexion_deg, "deg")}, ("tibia_com",),
                     gif, max_frames)


def _run_page(r: Any, what: str, path: str | Path, title: str, quantities: dict[str, tuple[Any, str]],
              paths: tuple[str, ...], gif: str | Path | None, max_frames: int) -> ViewResult:
    """Page of a knee result that carries its simulation (``r.simulation``), with its status."""
    sim = r.simulation
    if sim is None or sim.model is None:
        raise lk.ModelError(f"{what}: the result carries no simulation (build it with the model's own function)")
    notes = [] if r.converged else [f"{what} {r.status.value}: {r.message}"]
    return lk.view(sim.model, sim, path, gif=gif, drawing=engin_2d_drawing(), title=title, max_frames=max_frames,
                   quantities=quantities, paths=paths, notes=notes)


def kick_page(r: Any, path: str | Path, *, gif: str | Path | None = None, max_frames: int = 400) -> ViewResult:
    """Page of a three-body (tibia + patella) kick (:func:`knee_models.patella_2d.kick`): the 2D
    knee's profiles and bone outlines, the patella with its groove contact and patellar ligament,
    every ligament by tension, both contacts with their normals.

    Raises
    ------
    linkage.ModelError
        A result without its simulation.
    """
    title = f"three-body knee kick (ligaments {r.ligament_setup or 'default'}, dt {r.dt_s:g} s)"
    return _run_page(r, "kick", path, title, {"flexion": (r.flexion_deg, "deg"), "quadriceps": (r.quadriceps_force_N, "N")},
                     (), gif, max_frames)


def imp_knee_page(path: str | Path, *, analysis: Any = None, gif: str | Path | None = None) -> ViewResult:
    """Page of the IMP knee of seed 003: the deck's ten lower pairs (the two condylar contacts as
    equivalent linkages of five revolutes each) with its four ligaments as tension-only springs
    (the flexible model of eq 2), at the design position and at the equilibrium under the deck's
    loads F1, F2; ligaments coloured by tension (slack dashed), loads as arrows.

    Parameters
    ----------
    path : str or Path
    analysis : knee_models.imp_knee.FlexibleAnalysis, optional
        A tension-only flexible equilibrium (default: :func:`~knee_models.imp_knee.flexible_analysis`
        at its default stiffness).
    gif : str or Path, optional

    Returns
    -------
    linkage.ViewResult

    Raises
    ------
    linkage.ModelError
        An analysis of the bilateral (not tension-only) model.
    """
    from . import imp_knee
    fl = analysis if analysis is not None else imp_knee.flexible_analysis(tension_only=True)
    if not fl.tension_only:
        raise lk.ModelError("imp_knee_page: expected the tension-only flexible analysis")
    model = lk.compile_linkage(imp_knee.flexible_linkage(stiffness_lbf_per_in=fl.stiffness_lbf_per_in,
                                                         tension_only=True))
    states = np.vstack([model.design_q, fl.q])
    quantities = {f"contact {c}": (np.array([np.nan, np.nan if v is None else v * imp_knee.FORCE_UNIT_N]), "N")
                  for c, v in fl.contact_force.items()}
    notes = [f"seed 003 Fig 7: femur FR (ground), tibia A, equivalent-linkage links B-I, ligaments J, K "
             f"(collaterals), L, M (cruciates) as tension-only springs of {fl.stiffness_lbf_per_in:.0e} lbf/in; "
             f"equilibrium {fl.status} ({fl.stability}), slack {list(fl.slack)}, tibia turned "
             f"{fl.tibia_rotation_deg:.1f} deg; deck inches shown in metres (x {imp_knee.LENGTH_UNIT_M})"]
    return lk.view(model, states, path, gif=gif, title="IMP knee of seed 003 (tension-only flexible model)",
                   quantities=quantities, notes=notes, up=(0.0, 1.0, 0.0),
                   labels=["design position (unloaded)", f"equilibrium under F1, F2 ({fl.status})"])


def knee_3d_drawing(model: lk.Model, q: Any, *, margin_m: float = SURFACE_MARGIN_M,
                    points: int = SURFACE_GRID_POINTS) -> Drawing:
    """The articular surfaces of a 3D knee (:func:`knee_models.knee_3d.build_knee_3d`) as meshes
    in their bones: each higher pair's femoral condyle (surface 1, on the femur) and tibial plateau
    (surface 2, on the tibia), sampled from the model's own surfaces over the range of contact
    parameters that the configurations ``q`` (n, nq) use, ``margin_m`` [m] beyond it (a sphere cap
    is cut at its rim).

    Raises
    ------
    linkage.ModelError
        ``q`` of the wrong shape, a negative margin, fewer than 2 grid points, or a pair whose
        surfaces are not two-parameter surfaces.
    """
    Q = np.asarray(q, dtype=float)
    if Q.ndim == 1:
        Q = Q.reshape(1, -1)
    if Q.ndim != 2 or Q.shape[1] != model.nq or len(Q) == 0:
        raise lk.ModelError(f"knee_3d_drawing: expected configurations of shape (n, {model.nq}), got {np.shape(q)}")
    if not (np.isfinite(margin_m) and margin_m >= 0.0) or points < 2:
        raise lk.ModelError(f"knee_3d_drawing: margin must be >= 0 m and points >= 2, got {margin_m!r}, {points!r}")
    meshes: dict[str, list[Mesh]] = {}
    for rec in model.pair_records:
        hp = rec.pair
        if int(hp.surface1.n_params) != 2 or int(hp.surface2.n_params) != 2:
            raise lk.ModelError(f"knee_3d_drawing: pair {hp.name!r} is not a surface-on-surface contact")
        for k, (body, surface, frame, what, color) in enumerate(
                ((hp.body1, hp.surface1, hp.frame1, "condyle", CONDYLE_COLOR),
                 (hp.body2, hp.surface2, hp.frame2, "plateau", PLATEAU_COLOR))):
            used = Q[:, rec.iq + 2 * k:rec.iq + 2 * k + 2]
            x, z = (np.linspace(used[:, a].min() - margin_m, used[:, a].max() + margin_m, points) for a in (0, 1))
            mesh = surface_mesh(surface, x.tolist(), z.tolist(), rotation=frame.rotation, translation=frame.translation,
                                name=f"{hp.name} {what}", color=color, opacity=0.6)
            if mesh is not None:
                meshes.setdefault(body, []).append(mesh)
    return Drawing({b: BodyShape(meshes=tuple(m)) for b, m in meshes.items()},
                   notes=(f"femoral condyles and tibial plateaus: the model's contact surfaces over the contact "
                          f"points this run used, {1e3 * margin_m:g} mm beyond; bones drawn as lines through "
                          "their ligament attachments (no bone geometry)",),
                   replaces_pairs=tuple(rec.name for rec in model.pair_records))


def pulse_3d_page(resp: knee_3d.Knee3DResponse, path: str | Path | None, *, gif: str | Path | None = None,
                  max_frames: int = 400, margin_m: float = SURFACE_MARGIN_M) -> ViewResult:
    """Page of a 3D-knee pulse response (:func:`knee_models.knee_3d.pulse_response_3d`): the
    femur (fixed) and tibia with their articular surfaces (:func:`knee_3d_drawing`), every ligament
    bundle coloured by tension (slack dashed; the hover names each), both contacts with their
    normals (an open compartment shows its two closest points), the pulse as an arrow; the caption
    gives the time, the contact force per condyle ("open" while a compartment is open), the flexion
    and the ACL's force.

    Parameters
    ----------
    resp : Knee3DResponse
        Must carry its simulation (``resp.simulation``), as every response built by
        :func:`~knee_models.knee_3d.response_from_result` does.
    path : str or Path or None
        The page (``*.html``; None: only the animation and the result's page text).
    gif : str or Path, optional
        Also an animation (``*.gif`` / ``*.mp4``).
    max_frames : int
    margin_m : float
        Reach of the surface patches beyond the contact points used [m].

    Returns
    -------
    linkage.ViewResult

    Raises
    ------
    linkage.ModelError
        A response without its simulation, a page name that is not ``*.html``.
    """
    sim = resp.simulation
    if sim is None or sim.model is None:
        raise lk.ModelError("pulse_3d_page: the response carries no simulation (build it with "
                            "knee_models.knee_3d.pulse_response_3d or response_from_result)")
    p = resp.pulse
    load = "no pulse" if p is None else (f"{p.shape} {p.kind} pulse {p.amplitude:g} {'N' if p.is_force else 'N m'}, "
                                         f"{p.duration_s:g} s")
    title = f"3D knee ({resp.ligament_set}): {load} ({resp.method}/{resp.integrator}, dt {resp.dt_s:g} s)"
    quantities: dict[str, tuple[Any, str]] = {"flexion": (resp.jcs["flexion_deg"], "deg")}
    if "ACL" in resp.ligament_force_N:
        quantities["ACL"] = (resp.ligament_force_N["ACL"], "N")
    notes = [] if resp.converged else [f"3D knee pulse {resp.status_value}: {resp.message}"]
    return lk.view(sim.model, sim, path, gif=gif, drawing=knee_3d_drawing(sim.model, sim.q, margin_m=margin_m),
                   title=title, max_frames=max_frames, quantities=quantities, paths=(), notes=notes,
                   caption_elements=())


__all__ = ["engin_2d_drawing", "pulse_page", "kick_page", "imp_knee_page", "knee_3d_drawing", "pulse_3d_page"]
