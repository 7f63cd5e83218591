"""``arthrolab knee3d pulse | laxity | methods | sensitivity | figures``: the 3D knee of
:mod:`knee_models.knee_3d` (argument parsing and printing only). With ``--json`` every command
prints exactly one JSON document on stdout; progress goes to stderr."""
from __future__ import annotations

import argparse
from typing import Any, Mapping

from linkage.clitools import (ANIMATION_SUFFIXES, PAGE_SUFFIXES, Progress, add_json_option, add_quiet_option,
                              check_output_path, emit_json, finish_command, finite_float, finite_int, to_jsonable)
from linkage.compiled_fns.backend import add_backend_option
from linkage.exceptions import ModelError

from . import knee_3d as k3


def _add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ligaments", choices=k3.LIGAMENT_SETS, default="schutte",
                   help="ligament set: seed 004's 13 bundles or the Lenhart 2015 strands (default schutte)")
    p.add_argument("--reading", choices=k3.SURFACE_READINGS, default="ridge",
                   help="reading of seed 002's lost sign (default ridge; see knee_models/docs/knee_3d.md)")


def _config(args: argparse.Namespace, coordinates: str = "grood_suntay") -> k3.Knee3DConfig:
    return k3.Knee3DConfig(ligament_set=args.ligaments, geometry=k3.seed002_geometry(args.reading),
                           coordinates=coordinates)


def _add_pulse_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--kind", choices=k3.PULSE_KINDS, default="anterior", help="pulse: a force or a moment on the tibia")
    p.add_argument("--amplitude", type=finite_float(positive=True), default=100.0,
                   help="pulse amplitude [N for forces, N m for moments] (default 100)")
    p.add_argument("--duration", type=finite_float(positive=True), default=0.05, help="pulse duration [s]")
    p.add_argument("--shape", choices=k3.PULSE_SHAPES, default="rectangular", help="pulse shape in time")
    p.add_argument("--dt", type=finite_float(positive=True), default=1e-3, help="time step [s] (seed 001: 1e-4)")
    p.add_argument("--t-end", type=finite_float(positive=True), default=None,
                   help="end of the run [s] (default twice the pulse)")


def pulse_document(args: argparse.Namespace) -> dict[str, Any]:
    """The JSON document of ``knee3d pulse``: the 2D command's keys (setup, shape, amplitude,
    duration_s, method, integrator, dt_s, series, peaks, events, open_intervals, status) and
    ``contact_points`` per condyle with its open and closed intervals."""
    pulse = k3.Pulse(args.kind, args.amplitude, args.duration, args.shape)
    with Progress("knee3d pulse", "steps", quiet=args.quiet) as bar:
        r = k3.pulse_response_3d(_config(args, args.coordinates), pulse, method=args.method,
                                 integrator=args.integrator, dt_s=args.dt, t_end_s=args.t_end, start=args.start,
                                 progress=bar, backend=args.backend)
    doc: dict[str, Any] = dict(r.as_dict())
    doc.update(setup=r.ligament_set, shape=pulse.shape, amplitude=pulse.amplitude,
               amplitude_unit="N" if pulse.is_force else "N m", duration_s=pulse.duration_s, start=args.start,
               reading=args.reading,
               open_intervals={c: [{"t_open_s": o.t_open_s, "t_close_s": o.t_close_s} for o in r.open_intervals[c]]
                               for c in k3.CONDYLES})
    if args.plot:
        from .knee_3d_figures import plot_pulse_3d
        doc["figure"] = plot_pulse_3d(r, args.plot)
    if args.html or args.gif:
        from .views import pulse_3d_page
        page = pulse_3d_page(r, args.html, gif=args.gif)
        if args.html:
            doc["html"] = str(page.path)
        if args.gif:
            doc["gif"] = str(page.gif_path)
    out: dict[str, Any] = to_jsonable(doc)
    return out


def cmd_pulse(args: argparse.Namespace) -> int:
    check_output_path(args.plot, "--plot")
    check_output_path(args.html, "--html", suffixes=PAGE_SUFFIXES)
    check_output_path(args.gif, "--gif", suffixes=ANIMATION_SUFFIXES)
    doc = pulse_document(args)
    return finish_command(args, doc, _print_pulse)


def _num(v: Any, spec: str) -> str:
    """``v`` formatted by ``spec``; 'n/a' for null (a quantity of a run that did not converge)."""
    return "n/a" if v is None else format(v, spec)


def _print_pulse(doc: Mapping[str, Any], args: argparse.Namespace) -> None:
    print(f"3D knee pulse ({doc['setup']}, {doc['reading']}, {doc['shape']} {doc['kind'] if 'kind' in doc else args.kind} "
          f"{doc['amplitude']} {doc['amplitude_unit']}, {doc['duration_s']} s, {doc['method']}/{doc['integrator']}, "
          f"dt {doc['dt_s']} s): {doc['status']}")
    if doc["status"] != "converged":
        print(f"  {doc['message']} (peaks n/a: the run did not reach its end)")
    for c, v in doc["peak_contact_force_N"].items():
        print(f"  peak {c} contact force: {_num(v, '.1f')} N")
    for k, v in doc["peak_ligament_force_N"].items():
        print(f"  peak {k}: {_num(v, '.1f')} N")
    for c, opens in doc["open_intervals"].items():
        for o in opens:
            print(f"  {c} compartment open from {o['t_open_s']:.4f} s to {o['t_close_s']}")
    print(f"  backend {doc['backend']} (build {doc['build_time_s']:.2f} s), wall {doc['wall_time_s']:.2f} s, "
          f"energy balance {doc['energy_balance_J']:.3g} J")
    for key, what in (("html", "page"), ("gif", "animation")):
        if key in doc:
            print(f"  {what}: {doc[key]}")


def laxity_document(args: argparse.Namespace) -> dict[str, Any]:
    """The JSON document of ``knee3d laxity``: the 2D command's keys (setup, flexion_deg, force_N,
    anterior_mm, posterior_mm, passive_path, status) for the drawer, the rotation and varus-valgus
    curves, and the table against the published values."""
    from . import knee_3d_laxity as kl
    plan: list[tuple[str, float, tuple[float, ...]]]
    if args.flexion is None:
        plan = list(kl.DEFAULT_PLAN)
    else:
        plan = [("drawer", a, (*kl.DEFAULT_DRAWER_N, 200.0)) for a in args.flexion]
        plan += [("rotation", a, (1.0, 3.0, 4.0, 5.0)) for a in args.flexion]
        plan += [("varus_valgus", a, kl.DEFAULT_VARUS_NM) for a in args.flexion]
    t = kl.laxity_table(args.ligaments, geometry=k3.seed002_geometry(args.reading), plan=plan, path=args.path,
                        path_flexions_deg=tuple(float(a) for a in range(0, 91, 15)))
    drawers = [c for c in t.curves if c.test == "drawer"]
    force = args.force

    def at(c: Any, load: float) -> float | None:
        """The curve's displacement at ``load`` [mm]; None for a load the curve did not run (a
        failed point is NaN, null in the JSON)."""
        try:
            return float(c.at(load))
        except ModelError:
            return None

    def negated(x: float | None) -> float | None:
        return None if x is None else -x
    doc: dict[str, Any] = {
        "setup": args.ligaments, "reading": args.reading, "flexion_deg": [c.flexion_deg for c in drawers],
        "force_N": force, "anterior_mm": [at(c, force) for c in drawers],
        "posterior_mm": [negated(at(c, -force)) for c in drawers],
        "slack_range_mm": [c.slack_range for c in drawers],
        "rotation": [c.as_dict() for c in t.curves if c.test == "rotation"],
        "varus_valgus": [c.as_dict() for c in t.curves if c.test == "varus_valgus"],
        "drawer": [c.as_dict() for c in drawers],
        "table": [r.as_dict() for r in t.rows],
        "passive_path": None if t.passive_path is None else t.passive_path.as_dict(),
        "status": t.status_value, "message": t.message}
    out: dict[str, Any] = to_jsonable(doc)
    return out


def cmd_laxity(args: argparse.Namespace) -> int:
    doc = laxity_document(args)
    return finish_command(args, doc, _print_laxity)


def _print_laxity(doc: Mapping[str, Any], _args: argparse.Namespace) -> None:
    print(f"3D knee laxity ({doc['setup']}, {doc['reading']}): {doc['status']}")
    for a, ant, post in zip(doc["flexion_deg"], doc["anterior_mm"], doc["posterior_mm"]):
        print(f"  drawer {a:5.1f} deg at +-{doc['force_N']:g} N: anterior {ant} mm, posterior {post} mm")
    for r in doc["table"]:
        print(f"  {r['test']:13s} {r['quantity']:9s} {r['flexion_deg']:5.1f} deg  published {r['published_value']}"
              f" ({r['published_load']})  model {r['model_value']} ({r['model_load']})  [{r['source']}]")


def methods_document(args: argparse.Namespace) -> dict[str, Any]:
    """The JSON document of ``knee3d methods``: seed 000 Table 3.1 for the 3D knee."""
    pulse = k3.Pulse(args.kind, args.amplitude, args.duration, args.shape)
    mc = k3.method_comparison_3d(_config(args), pulse, dt_s=args.dt, t_end_s=args.t_end or 2.0 * args.duration)
    return mc.as_dict()


def cmd_methods(args: argparse.Namespace) -> int:
    doc = methods_document(args)
    return finish_command(args, doc, _print_methods)


def _print_methods(doc: Mapping[str, Any], _args: argparse.Namespace) -> None:
    print(f"3D knee, Table 3.1 ({doc['ligament_set']}, dt {doc['dt_s']} s, to {doc['t_end_s']} s): {doc['status']}")
    for r in doc["rows"]:
        print(f"  {r['method']:8s} {r['integrator']:20s} medial {_num(r['peak_medial_N'], '9.2f')} N "
              f"({_num(r['medial_dev_pct'], '+.2f')} %)  lateral {_num(r['peak_lateral_N'], '9.2f')} N "
              f"({_num(r['lateral_dev_pct'], '+.2f')} %)  ACL {_num(r['peak_acl_N'], '8.2f')} N "
              f"({_num(r['acl_dev_pct'], '+.2f')} %)  {r['wall_time_s']:.2f} s  {r['status']}")


def sensitivity_document(args: argparse.Namespace) -> dict[str, Any]:
    """The JSON document of ``knee3d sensitivity``: first-order and total indices per output."""
    from . import knee_3d_sensitivity as ks
    spec = ks.StudySpec(ligament_set=args.ligaments, reading=args.reading, n_base=args.samples, seed=args.seed,
                        dt_s=args.dt, drawer_flexion_deg=None if args.no_drawer else 25.0)
    with Progress("knee3d sensitivity", "runs", quiet=args.quiet) as bar:
        res = ks.sensitivity_study(spec, executor=args.executor, workers=args.workers, scheduler=args.scheduler,
                                   results_file=args.out, progress=bar)
    return res.as_dict()


def cmd_sensitivity(args: argparse.Namespace) -> int:
    check_output_path(args.out, "--out")
    doc = sensitivity_document(args)
    return finish_command(args, doc, _print_sensitivity)


def _print_sensitivity(doc: Mapping[str, Any], _args: argparse.Namespace) -> None:
    print(f"3D knee sensitivity ({doc['runs']} runs, {doc['resumed']} resumed, {doc['executor']}): {doc['status']}")
    for o in doc["outputs"]:
        for p in doc["parameters"]:
            print(f"  {o:20s} {p:28s} S1 {doc['first_order'][o][p]}  ST {doc['total'][o][p]}")


def cmd_figures(args: argparse.Namespace) -> int:
    check_output_path(args.out, "--out", directory=True)
    from .knee_3d_figures import write_figures
    paths = write_figures(args.out, ligament_set=args.ligaments, reading=args.reading, dt_s=args.dt)
    if args.json:
        emit_json({"figures": paths, "status": "converged"})
    else:
        for p in paths:
            print(p)
    return 0


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """Add ``knee3d`` and its subcommands to the ``arthrolab`` parser."""
    top = sub.add_parser("knee3d", help="the 3D dynamic knee (seed 002 / seed 000 section 3.2)")
    ksub = top.add_subparsers(dest="knee3d_command", required=True, metavar="COMMAND")

    p = ksub.add_parser("pulse", help="response to an external pulse (forces, moments)")
    _add_model_options(p)
    _add_pulse_options(p)
    p.add_argument("--method", choices=("newmark", "ede", "mde"), default="mde", help="formulation of the dynamics")
    p.add_argument("--integrator", choices=("euler", "semi_implicit_euler", "rk4"), default="rk4",
                   help="integrator of ede / mde (newmark ignores it)")
    p.add_argument("--coordinates", choices=k3.COORDINATES, default="grood_suntay",
                   help="joint coordinates the output reports")
    p.add_argument("--start", choices=("rest", "full_extension"), default="rest", help="initial state")
    p.add_argument("--plot", default=None, help="write the figure (PNG) here")
    p.add_argument("--html", default=None, metavar="FILE",
                   help="write a page of the knee in motion (surfaces, ligaments by tension, contacts)")
    p.add_argument("--gif", default=None, metavar="FILE", help="write an animation of it (*.gif, or *.mp4 with ffmpeg or the video extra)")
    add_backend_option(p)
    add_json_option(p)
    add_quiet_option(p)
    p.set_defaults(func=cmd_pulse)

    p = ksub.add_parser("laxity", help="drawer, rotation and varus-valgus laxity, passive path, against published knees")
    _add_model_options(p)
    p.add_argument("--flexion", type=finite_float(minimum=-10.0, maximum=120.0), nargs="+", default=None,
                   help="flexion angles [deg] (default: the bench's angles per test)")
    p.add_argument("--force", type=finite_float(positive=True), default=89.0, help="drawer force reported [N]")
    p.add_argument("--path", action="store_true", help="also the passive flexion path 0-90 deg")
    add_json_option(p)
    p.set_defaults(func=cmd_laxity)

    p = ksub.add_parser("methods", help="seed 000 Table 3.1 for the 3D knee (EDE / MDE x Euler / RK4, Newmark)")
    _add_model_options(p)
    _add_pulse_options(p)
    add_json_option(p)
    p.set_defaults(func=cmd_methods)

    p = ksub.add_parser("sensitivity", help="Sobol indices of ligament data (serial, process pool or Dask)")
    _add_model_options(p)
    p.add_argument("--samples", type=finite_int(minimum=2), default=8, help="base samples n (a power of 2)")
    p.add_argument("--executor", choices=("serial", "process", "dask"), default="serial",
                   help="where the runs go: this process, a process pool or a Dask cluster")
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (with --executor dask)")
    p.add_argument("--workers", type=finite_int(minimum=1), default=None, help="worker processes")
    p.add_argument("--out", required=True, help="results file (JSON Lines; an existing one is resumed)")
    p.add_argument("--seed", type=finite_int(minimum=0), default=20240607, help="seed of the Sobol design")
    p.add_argument("--dt", type=finite_float(positive=True), default=1e-3, help="time step of the pulse runs [s]")
    p.add_argument("--no-drawer", action="store_true", help="leave out the anterior laxity (faster)")
    add_json_option(p)
    add_quiet_option(p)
    p.set_defaults(func=cmd_sensitivity)

    p = ksub.add_parser("figures", help="ligament and contact forces, joint coordinates, drawer against published")
    _add_model_options(p)
    p.add_argument("--out", required=True, help="folder for the PNG files")
    p.add_argument("--dt", type=finite_float(positive=True), default=1e-3, help="time step of the runs [s]")
    add_json_option(p)
    p.set_defaults(func=cmd_figures)


__all__ = ["register", "pulse_document", "laxity_document", "methods_document", "sensitivity_document"]
