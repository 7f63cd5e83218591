"""``arthrolab knee imp | pulse | impact | kick | laxity | figures``: the knee models' command line
(argument parsing and printing only; the work is done by :mod:`knee_models.imp_knee`, the 2D
knee modules :mod:`knee_models.pulse_2d`, :mod:`knee_models.impact_2d`, :mod:`knee_models.laxity`,
:mod:`knee_models.figures_2d` and :mod:`knee_models.patella_2d`). ``imp`` reports in deck units
(lbf, inches); the 2D dynamic knees in SI with degrees where a key says so. Every command prints
exactly one JSON document on stdout with ``--json``."""
from __future__ import annotations

import argparse
from typing import Any, Mapping

from linkage.compiled_fns.backend import add_backend_option, backend_fields
from linkage.clitools import PAGE_SUFFIXES, add_json_option, check_output_path, emit_json, finish_command, finite_float

from . import engin_2d, imp_knee, impact_2d, laxity, patella_2d, pulse_2d

#: Stiffnesses of the tension-only flexible sweep [lbf/in] (continuation, ascending).
FLEXIBLE_SWEEP_LBF_PER_IN = (1e4, 1e5, 1e6, 1e7, 1e8)


def _flexible_row(x: "imp_knee.FlexibleAnalysis") -> dict[str, object]:
    return {"stiffness_lbf_per_in": x.stiffness_lbf_per_in, "status": x.status, "iterations": x.iterations,
            "ligament_force": dict(x.ligament_force), "contact_force": dict(x.contact_force),
            "slack": list(x.slack), "tibia_rotation_deg": x.tibia_rotation_deg}


def document(model: str) -> dict[str, Any]:
    """The JSON document of ``arthrolab knee imp --model MODEL``."""
    deck = imp_knee.read_knee_deck()
    lp = imp_knee.lower_pair_analysis(deck)
    base = {"model": model, "deck": str(imp_knee.DECK_PATH),
            "units": {"length": "in", "force": "lbf", "moment": "lbf in"},
            "loops": lp.loops, "removal_sequence": list(lp.removal_sequence)}
    if model == "lower-pair":
        f = lp.forces
        base.update(links=lp.links, joints=lp.joints, loop_joints=[list(x) for x in lp.loop_joints],
                    grubler_spatial=lp.grubler_spatial, mobility=lp.mobility,
                    mobility_default_tolerance=lp.mobility_default_tol, finite_mobility=lp.finite_mobility,
                    singular=lp.singular, ligament_force=dict(f.ligament_force),
                    contact_force=dict(f.contact_force), joint_reactions=dict(f.joint_reactions),
                    status=f.status, message=f.message, unbalanced_generalised_force_SI=f.residual_N,
                    first_order_tibia_twist=dict(lp.tibia_twist),
                    mobility_after_removal=dict(lp.removal_mobility),
                    tension_only_steps=[{"links": list(s.links), "tensions_lbf": {
                        k: None if v is None else v / imp_knee.FORCE_UNIT_N for k, v in s.tensions.items()},
                        "mobility": s.mobility, "status": s.status.value, "compressed": list(s.removed)}
                        for s in lp.tension_only.steps],
                    deck_warnings=list(lp.deck_warnings))
        h = imp_knee.held_analysis(deck)
        base["imp_hold"] = {
            "note": "IMP-style resolution: the free (singular) coordinate held as IMP holds an FGC; "
                    "every number below carries that hold",
            "hold_joint": h.hold_joint, "holding_torque_lbf_in": h.hold_torque_lbf_in,
            "imp_rule_joint": h.imp_rule_joint, "status": h.status,
            "ligament_force": {"L": h.preload_family["J=0"]["L"], "M": h.preload_family["J=0"]["M"],
                               "J": None, "K": None},
            "preload_family": {k: dict(v) for k, v in h.preload_family.items()},
            "least_preload_member": h.min_preload,
            "contacts_compressive_for_J_at_least_lbf": max(h.contact_compressive_from.values()),
            "removal_sequence": list(h.removal_sequence), "removal_steps": list(h.removal_steps),
            "final_status": h.final_status}
    elif model == "rigid":
        r = imp_knee.rigid_analysis(deck)
        base.update(links=r.links, joints=r.joints, loops=r.loops, grubler_spatial=r.grubler_spatial,
                    mobility=r.mobility, singular=r.singular, ligament_force=dict(r.forces.ligament_force),
                    contact_force=dict(r.forces.contact_force), joint_reactions=dict(r.forces.joint_reactions),
                    status=r.forces.status, message=r.forces.message,
                    twist_difference_to_lower_pair=r.twist_difference,
                    equivalent_axes_error_in=r.equivalent_axes_error_in,
                    slack_grubler=r.slack_eq1, slack_mobility=dict(r.slack_mobility))
    elif model == "flexible":
        fa = imp_knee.flexible_analysis(deck)
        base.update(links=10, joints=18, grubler_spatial=fa.grubler_spatial, mobility=fa.grubler_spatial,
                    stiffness_lbf_per_in=fa.stiffness_lbf_per_in, ligament_force=dict(fa.ligament_force),
                    contact_force=dict(fa.contact_force), joint_reactions={}, status=fa.status,
                    iterations=fa.iterations, stability=fa.stability,
                    tibia_rotation_deg=fa.tibia_rotation_deg, tibia_translation_in=fa.tibia_translation_in,
                    stiffness_sweep=[_flexible_row(x) for x in imp_knee.stiffness_sweep(deck)])
        to_sweep = imp_knee.stiffness_sweep(deck, FLEXIBLE_SWEEP_LBF_PER_IN, tension_only=True)
        to = imp_knee.flexible_analysis(deck, stiffness_lbf_per_in=fa.stiffness_lbf_per_in, tension_only=True)
        # the seed's removal rule in the flexible model: tension-only springs go slack in compression
        base.update(removal_sequence=list(to.slack),
                    tension_only=dict(_flexible_row(to), stability=to.stability,
                                      sweep=[_flexible_row(x) for x in to_sweep]))
    elif model == "anatomical":
        from . import imp_anatomical
        a = imp_anatomical.anatomical_analysis()
        p = a.path
        base.update(units={"length": "mm", "angle": "deg"}, links=a.links, joints=a.joints, loops=a.loops,
                    grubler_spatial=a.grubler_spatial, eq1=a.eq1, mobility=a.mobility, singular=a.singular,
                    ligament_length_mm=dict(a.ligament_length_mm), slack_mobility=dict(a.slack_mobility),
                    slack_gap_first_step_mm=dict(a.slack_gap_first_step_mm),
                    removal_sequence=[a.slack_ligament] if a.slack_ligament else [],
                    ligament_force={}, contact_force={}, joint_reactions={},
                    contact_points_mm=dict(a.contact_points_mm), status=a.status,
                    path=None if p is None else {"released": p.slack, "flexion_deg": list(p.flexion_deg),
                                                 "tibial_rotation_deg": list(p.rotation_deg),
                                                 "ap_translation_mm": list(p.ap_mm),
                                                 "released_gap_mm": list(p.slack_gap_mm),
                                                 "status": p.status, "reason": p.reason})
    else:
        raise ValueError(f"unknown model {model!r}")
    return base


def cmd_imp(args: argparse.Namespace) -> int:
    doc = document(args.model)
    if getattr(args, "html", None):
        from .views import imp_knee_page
        doc["html"] = str(imp_knee_page(args.html).path)
    return finish_command(args, doc, _print_imp, success=("converged", "infeasible"))


def _print_imp(doc: Mapping[str, Any], args: argparse.Namespace) -> None:
    print(f"IMP knee ({args.model}), deck {doc['deck']} [in, lbf]")
    for key in ("links", "joints", "loops", "grubler_spatial", "mobility", "status"):
        print(f"  {key}: {doc.get(key)}")
    if doc.get("message"):
        print(f"  message: {doc['message']}")
    for k, v in doc["ligament_force"].items():
        print(f"  ligament {k}: " + ("undetermined" if v is None else f"{v:10.2f} lbf"))
    for k, v in doc["contact_force"].items():
        print(f"  contact {k}: " + ("undetermined" if v is None else f"{v:10.2f} lbf"))
    if "tension_only" in doc:
        print("  tension-only springs (compressed ones go slack), stiffness continuation:")
        for row in doc["tension_only"]["sweep"]:
            lig = " ".join(f"{k}={v:8.1f}" for k, v in row["ligament_force"].items())
            con = " ".join(f"{k}=" + ("   undet." if v is None else f"{v:8.1f}")
                           for k, v in row["contact_force"].items())
            print(f"    k = {row['stiffness_lbf_per_in']:8.2g} lbf/in  {row['status']:9s} {lig}  {con}  "
                  f"slack {','.join(row['slack']) or '-'}  rotation {row['tibia_rotation_deg']:6.3f} deg")


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """Add ``knee`` (with its ``imp`` subcommand) to the ``arthrolab`` parser."""
    knee = sub.add_parser("knee", help="classic knee models of the source documents")
    ksub = knee.add_subparsers(dest="knee_command", required=True, metavar="MODEL")
    p = ksub.add_parser("imp", help="the IMP knee linkage of seed 003 (repaired appendix deck)")
    p.add_argument("--model", choices=("lower-pair", "rigid", "flexible", "anatomical"), default="lower-pair",
                   help="which model of the deck: lower-pair (the deck as written), rigid ligament links, "
                        "flexible ligament springs, or the anatomical linkage (default lower-pair)")
    p.add_argument("--html", default=None, metavar="FILE",
                   help="also write a page of the knee (tension-only flexible model, design and equilibrium; "
                        "default: no page)")
    add_json_option(p)
    p.set_defaults(func=cmd_imp)
    register_knee_commands(ksub)
    from . import cli_3d
    cli_3d.register(sub)


def _setup_doc(setup: engin_2d.LigamentSetup) -> dict[str, Any]:
    """What every 2D command says about its set-up: name, law, how it starts and its slide."""
    return {"setup": setup.name, "law": setup.law, "start_rule": setup.start_rule}


def pulse_document(args: argparse.Namespace) -> dict[str, Any]:
    """The JSON document of ``knee pulse``."""
    setup = engin_2d.get_setup(args.setup)
    r = pulse_2d.pulse_response(setup, shape=args.shape, amplitude_N=args.amplitude, duration_s=args.duration,
                                t_end_s=args.t_end, method=args.method, integrator=args.integrator, dt_s=args.dt,
                                gravity=args.gravity, backend=getattr(args, "backend", "auto"))
    doc: dict[str, Any] = {**r.as_dict(), **_setup_doc(setup), **backend_fields(r.simulation)}
    doc["units"] = {"max_closure_residual": "1 (unit-free)"}
    if args.plot:
        from .figures_2d import plot_pulse
        plot_pulse(r, args.plot)
    if getattr(args, "html", None):
        from .views import pulse_page
        doc["html"] = str(pulse_page(r, args.html).path)
    return doc


def impact_document(args: argparse.Namespace) -> dict[str, Any]:
    """The JSON document of ``knee impact``: the classical ratio (bilateral, as seed 000 defines it)
    with its tensile flag and the unilateral ratio; with ``--duration`` a finite rectangular pulse
    of 1 N s, unilateral, with its least and largest contact force and the time the joint was open."""
    setup = engin_2d.get_setup(args.setup)
    r = impact_2d.impact_ratio(args.flexion, args.beta, setup=setup)
    doc: dict[str, Any] = {**_setup_doc(setup), "flexion_deg": r.flexion_deg, "beta_deg": r.beta_deg,
                           "contact_path": r.contact_path, "tibial_contact_u_mm": 1e3 * r.tibial_contact_u_m,
                           "classical_contact_impulse_ratio": r.contact_impulse_ratio,
                           "classical_tensile": r.tensile,
                           "unilateral_contact_impulse_ratio": r.unilateral_contact_impulse_ratio,
                           "delta_theta_dot_rad_s_per_Ns": r.delta_theta_dot_rad_s,
                           "unilateral_delta_theta_dot_rad_s_per_Ns": r.unilateral_delta_theta_dot_rad_s,
                           "residual": r.residual, "status": r.status.value, "message": r.message,
                           "units": {"classical_contact_impulse_ratio": "1 (contact impulse / external impulse)",
                                     "unilateral_contact_impulse_ratio": "1 (contact impulse / external impulse)",
                                     "finite_contact_impulse_ratio": "1 (per 1 N s)",
                                     "residual": "m/s | rad/s (constraint velocity after the impact)"}}
    if args.duration is not None:
        s = impact_2d.duration_sweep((args.duration,), impulse_Ns=1.0, flexion_deg=args.flexion, beta_deg=args.beta,
                                     setup=setup, dt_s=args.dt, unilateral=not args.bilateral)
        run = s.runs[0]
        doc.update(duration_s=args.duration, finite_contact="bilateral" if args.bilateral else "unilateral",
                   finite_contact_impulse_ratio=run.contact_impulse_Ns,
                   finite_max_contact_force_N=run.peak_contact_force_N,
                   finite_min_contact_force_N=run.min_contact_force_N, finite_open_time_s=run.contact_open_s,
                   finite_classical_contact_impulse_ratio=s.classical_contact_impulse_Ns,
                   status=s.status.value, message=s.message)
    return doc


def _check_run_outputs(args: argparse.Namespace) -> None:
    """Refuse an unwritable ``--plot`` or ``--html`` file before a dynamic run starts."""
    check_output_path(args.plot, "--plot")
    check_output_path(getattr(args, "html", None), "--html", suffixes=PAGE_SUFFIXES)


def _add_run_output_options(parser: argparse.ArgumentParser) -> None:
    """``--html``, ``--backend`` and ``--json``: the options the dynamic 2D runs end with."""
    parser.add_argument("--html", default=None, metavar="FILE",
                        help="write a page of the knee in motion (linkage.view; default: no page)")
    add_backend_option(parser)
    add_json_option(parser)


def cmd_pulse(args: argparse.Namespace) -> int:
    _check_run_outputs(args)
    doc = pulse_document(args)
    return finish_command(args, doc, _print_pulse)


def _print_pulse(doc: Mapping[str, Any], _args: argparse.Namespace) -> None:
    print(f"2D knee pulse ({doc['setup']}, {doc['shape']} {doc['amplitude_N']} N, {doc['duration_s']} s, "
          f"{doc['method']}/{doc['integrator']}, dt {doc['dt_s']} s): {doc['status']}")
    print(f"  start: {doc['start_rule']}; free slide {1e3 * doc['start_free_slide_m']:.1f} mm")
    print(f"  peak contact force {doc['peak_contact_force_N']:.1f} N, max extension {doc['max_extension_deg']:.2f} deg,"
          f" hyperextension {doc['max_hyperextension_deg']:.2f} deg, wall {doc['wall_time_s']:.2f} s")
    for k, v in doc["peak_group_force_N"].items():
        print(f"  peak {k}: {v:.1f} N")
    for o in doc["open_intervals"]:
        print(f"  joint open from {o['t_open_s']:.4f} s to {o['t_close_s']}")


def cmd_impact(args: argparse.Namespace) -> int:
    doc = impact_document(args)
    return finish_command(args, doc, _print_impact)


def _print_impact(doc: Mapping[str, Any], _args: argparse.Namespace) -> None:
    for k, v in doc.items():
        print(f"  {k}: {v}")


def kick_document(args: argparse.Namespace) -> dict[str, Any]:
    """The JSON document of ``knee kick`` (peaks; the series with ``--series``)."""
    setup = engin_2d.get_setup(args.ligaments)
    r = patella_2d.kick(amplitude_N=args.amplitude, duration_s=args.duration, t_end_s=args.t_end, dt_s=args.dt,
                        gravity=args.gravity, ligaments=setup, backend=getattr(args, "backend", "auto"))
    doc: dict[str, Any] = {**r.summary(), **_setup_doc(setup), **backend_fields(r.simulation)}
    doc["units"] = {"max_closure_residual": "1 (unit-free)", "patellofemoral_above_tibiofemoral_share": "1"}
    if args.series:
        doc.update(t_s=r.t_s, flexion_deg=r.flexion_deg, tibiofemoral_force_N=r.tibiofemoral_force_N,
                   patellofemoral_force_N=r.patellofemoral_force_N, quadriceps_force_N=r.quadriceps_force_N,
                   tibial_angular_acceleration_rad_s2=r.tibial_angular_acceleration_rad_s2)
    if args.plot:
        from .figures_2d import plot_kick
        plot_kick(r, args.plot)
    if getattr(args, "html", None):
        from .views import kick_page
        doc["html"] = str(kick_page(r, args.html).path)
    return doc


def cmd_kick(args: argparse.Namespace) -> int:
    _check_run_outputs(args)
    doc = kick_document(args)
    return finish_command(args, doc, _print_kick)


def _print_kick(doc: Mapping[str, Any], args: argparse.Namespace) -> None:
    print(f"three-body knee kick ({doc['setup']}; {args.amplitude:g} N quadriceps exp-sine, {args.duration:g} s, "
          f"dt {args.dt:g} s): {doc['status']}")
    band = doc["band_limited_peak_tibial_angular_acceleration_rad_s2"]
    print(f"  peak tibial angular acceleration: raw {doc['raw_peak_tibial_angular_acceleration_rad_s2']:.0f} "
          f"rad/s^2, {doc['band_limit_Hz']:g} Hz band-limited "
          + ("n/a (run too short to filter)" if band is None else f"{band:.0f}")
          + f" rad/s^2 (seed ~{doc['seed_peak_tibial_angular_acceleration_rad_s2']:.0f})")
    print(f"  quadriceps envelope: {doc['quadriceps_envelope']}")
    print(f"  patellar ligament k = {doc['patellar_ligament_k_N']:g} N/strain ({doc['patellar_ligament_k_source']})")
    print(f"  peak tibio-femoral {doc['peak_tibiofemoral_force_N']:.0f} N, patello-femoral "
          f"{doc['peak_patellofemoral_force_N']:.0f} N, least flexion {doc['min_flexion_deg']:.1f} deg")


def laxity_document(args: argparse.Namespace) -> dict[str, Any]:
    """The JSON document of ``knee laxity``: drawer at ``--force`` per flexion, the curves, the
    passive path (with the path each set-up's impact and pulses use) and the hyperextension curve."""
    setup = engin_2d.get_setup(args.setup)
    forces = sorted({0.0, *laxity.DRAWER_FORCES_N, float(args.force)})
    rep = laxity.laxity_report(engin_2d.laxity_knee(setup), flexions_deg=tuple(args.flexion), forces_N=forces)
    return {**rep.as_dict(float(args.force)), **_setup_doc(setup)}


def cmd_laxity(args: argparse.Namespace) -> int:
    doc = laxity_document(args)
    return finish_command(args, doc, _print_laxity)


def _print_laxity(doc: Mapping[str, Any], _args: argparse.Namespace) -> None:
    print(f"laxity bench ({doc['setup']}, {doc['law']} law): {doc['status']}")
    print(f"  start: {doc['start_rule']}")
    print(f"  drawer at {doc['force_N']:g} N, through the tibial centre, perpendicular to the tibial axis:")
    for fl, a, p, sl in zip(doc["flexion_deg"], doc["anterior_mm"], doc["posterior_mm"],
                            doc["start_free_slide_mm"]):
        fa = "failed" if a is None else f"{a:6.2f}"
        fp = "failed" if p is None else f"{p:6.2f}"
        print(f"    {fl:5.1f} deg: anterior {fa} mm, posterior {fp} mm (free slide {sl if sl is None else round(sl, 2)} mm)")
    print("  published normal knees: " + "; ".join(
        f"{p['device']} {p['flexion_deg']:g} deg {p['force_N'] or '?'} N: {p['anterior_mm']} mm" for p in doc["published"]))
    pp = doc["passive_path"]
    print("  passive path (flexion: tibial u_c / femoral x_c mm): " + ", ".join(
        f"{f:g}: {u if u is None else round(u, 1)} / {x if x is None else round(x, 1)}"
        for f, u, x in zip(pp["flexion_deg"], pp["tibial_contact_u_mm"], pp["femoral_contact_x_mm"])))


def cmd_figures(args: argparse.Namespace) -> int:
    check_output_path(args.out, "--out", directory=True)
    from .figures_2d import write_figures
    paths = write_figures(args.out, dt_s=args.dt, setup=engin_2d.get_setup(args.setup))
    doc = {"out": str(args.out), "setup": args.setup, "figures": [str(p) for p in paths], "status": "converged"}
    if args.json:
        emit_json(doc)
    else:
        print("\n".join(doc["figures"]))
    return 0


def register_knee_commands(knee_subparsers: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """Add ``pulse``, ``impact``, ``kick``, ``laxity`` and ``figures`` to an existing ``knee``
    sub-parser group."""
    setups = sorted(engin_2d.SETUPS)
    default = engin_2d.DEFAULT_SETUP.name
    positive = finite_float(positive=True)
    setup_help = f"ligament set-up of the 2D knee (default {default}, the physiological one)"
    p = knee_subparsers.add_parser("pulse", help="2D Engin-Moeinzadeh knee: response to an external pulse")
    p.add_argument("--setup", choices=setups, default=default, help=setup_help)
    p.add_argument("--shape", choices=pulse_2d.SHAPES, default="rectangular",
                   help="pulse shape in time (default rectangular)")
    p.add_argument("--amplitude", type=positive, default=100.0, help="pulse amplitude [N] (default 100)")
    p.add_argument("--duration", type=positive, default=0.05, help="pulse duration [s] (default 0.05)")
    p.add_argument("--method", choices=("newmark", "ede", "mde"), default="mde",
                   help="formulation of the dynamics (default mde)")
    p.add_argument("--integrator", choices=("euler", "semi_implicit_euler", "rk4"), default="rk4",
                   help="integrator of ede / mde (default rk4; newmark ignores it)")
    p.add_argument("--dt", type=positive, default=1e-4, help="time step [s] (default 1e-4)")
    p.add_argument("--t-end", dest="t_end", type=positive, default=None,
                   help="run length [s] (default: the pulse duration)")
    p.add_argument("--gravity", action="store_true", help="include gravity (default: off, as the seed)")
    p.add_argument("--plot", default=None, metavar="FILE",
                   help="write a figure of the response to FILE (default: no figure)")
    _add_run_output_options(p)
    p.set_defaults(func=cmd_pulse)
    q = knee_subparsers.add_parser("impact", help="2D knee: classical (and finite-duration) impact")
    q.add_argument("--setup", choices=setups, default=default, help=setup_help)
    q.add_argument("--flexion", type=finite_float(minimum=-10.0, maximum=80.0), default=35.0,
                   help="flexion [deg], on the set-up's passive path (default 35)")
    q.add_argument("--beta", type=finite_float(), default=0.0,
                   help="impulse direction [deg]: 0 posterior, 90 toward the femur, 180 anterior (default 0)")
    q.add_argument("--duration", type=positive, default=None,
                   help="also run a finite pulse of 1 N s of this duration [s] (default: classical impact only)")
    q.add_argument("--bilateral", action="store_true",
                   help="hold the contact bilateral in the finite run (default: unilateral)")
    q.add_argument("--dt", type=positive, default=1e-4, help="time step of the finite pulse [s] (default 1e-4)")
    add_json_option(q)
    q.set_defaults(func=cmd_impact)
    k = knee_subparsers.add_parser("kick", help="three-body knee (tibia + patella): quadriceps kicking pulse")
    k.add_argument("--amplitude", type=positive, default=patella_2d.KICK_QUADRICEPS_N,
                   help=f"quadriceps pulse 'amplitude' [N] (default {patella_2d.KICK_QUADRICEPS_N:g})")
    k.add_argument("--duration", type=positive, default=patella_2d.KICK_DURATION_S,
                   help=f"pulse duration [s] (default {patella_2d.KICK_DURATION_S:g})")
    k.add_argument("--t-end", dest="t_end", type=positive, default=None,
                   help="run length [s] (default: the pulse duration)")
    k.add_argument("--dt", type=positive, default=1e-4, help="time step [s] (default 1e-4)")
    k.add_argument("--gravity", action="store_true", help="include gravity (default: off)")
    k.add_argument("--ligaments", choices=setups, default=default, help=setup_help)
    k.add_argument("--series", action="store_true", help="include the time series in the JSON (default: peaks only)")
    k.add_argument("--plot", default=None, metavar="FILE", help="write a figure to FILE (default: no figure)")
    _add_run_output_options(k)
    k.set_defaults(func=cmd_kick)
    lx = knee_subparsers.add_parser("laxity", help="2D knee: drawer test, passive path, hyperextension (static)")
    lx.add_argument("--setup", choices=setups, default=default, help=setup_help)
    lx.add_argument("--flexion", type=finite_float(minimum=-10.0, maximum=80.0), nargs="+",
                    default=list(laxity.DRAWER_FLEXIONS_DEG),
                    help=f"flexion angles of the drawer test [deg] (default {' '.join(f'{a:g}' for a in laxity.DRAWER_FLEXIONS_DEG)})")
    lx.add_argument("--force", type=finite_float(positive=True, maximum=500.0), default=89.0,
                    help="drawer force reported [N]; the curves run 0 to +-134 N and include it (default 89)")
    add_json_option(lx)
    lx.set_defaults(func=cmd_laxity)
    f = knee_subparsers.add_parser("figures", help="2D knee: write the figures of seed 001 / seed 000 sections 3.3-3.5")
    f.add_argument("--out", required=True, metavar="DIR", help="folder for the figures (required; made if missing)")
    f.add_argument("--setup", choices=setups, default=default, help=setup_help)
    f.add_argument("--dt", type=positive, default=5e-4, help="time step of the runs [s] (default 5e-4)")
    add_json_option(f)
    f.set_defaults(func=cmd_figures)
