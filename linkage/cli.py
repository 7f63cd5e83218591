"""Subcommands of ``linkage`` for the ``arthrolab`` command: mobility, position, run, statics,
equilibrium, modes, simulate.

Units at this edge: angles on the command line and in the output are in degrees; translations
in deck length units (``--length-unit`` metres per deck unit, default 1: the deck is in metres);
forces in deck force units (``--force-unit`` newtons per deck unit, default 1), moments in deck
force x length; angular rates rad/s (IMP's convention). Residuals of force analyses are SI
(N | N m), as the analyses report them.

JSON documents (``--json``; exactly one on stdout):

* ``statics``: ``status``, ``message``, ``residual``, ``redundant_constraints``, ``reactions``
  (joint -> {force: [u, v, w], moment: [u, v, w]}, link 1 on link 2 along link 2's element axes,
  null for an indeterminate component), ``input_forces`` (joint -> list, one per variable),
  ``elements`` (name -> {kind, force, length, slack}), ``joints`` (the closed position),
  ``inputs`` (the joints held by unknown driving forces).
* ``equilibrium``: ``status``, ``iterations``, ``stability``, ``residual``, ``joints``,
  ``elements``, ``message``.
* ``modes``: ``status``, ``frequencies_hz`` (ascending), ``frequencies_rad_s``,
  ``damping_ratios``, ``mode_shapes`` (rows = modes, tangent coordinates),
  ``time_constants_s``, ``message``, ``position`` ("start" or "equilibrium"), ``joints``.
* ``simulate``: :func:`linkage.analysis.deck_runner.dynamics_document` (``t_s``, ``joints`` [deg | length],
  ``velocities`` [rad/s | length/s], ``element_forces``, ``contact_forces`` [force],
  ``energy_J`` (null unless conservative), ``kinetic_J``, ``potential_J``, ``closure_residual``,
  ``max_closure_residual``, ``steps``, ``newton_iterations`` (newmark), ``function_evaluations``,
  ``events``, ``method``, ``integrator``, ``wall_time_s``, ``status``, ``message``, ``units``)
  plus ``deck``, ``t_end_s``, ``dt_s``, ``output_every``, ``initial_conditions`` (joint ->
  {positions, velocities} as used, deck units) and ``notes``.
"""
from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from .analysis import MobilityOptions, close_loops, mobility, sweep
from .clitools import Progress, add_json_option, add_quiet_option, dumps_json, emit_json
from .compiled_fns.backend import add_backend_option, backend_fields
from .compiled import Model, compile_linkage
from .exceptions import ModelError


def _load(args: argparse.Namespace) -> tuple[Any, Model]:
    from .io.imp import read_deck
    deck = read_deck(args.deck, length_unit_m=args.length_unit, force_unit_N=args.force_unit)
    return deck, compile_linkage(deck.linkage)


def to_deck_units(model: Model, joint: str, values: np.ndarray, length_unit_m: float) -> list[float]:
    """Joint variables SI -> deck units (degrees for angles, deck length units)."""
    kinds = model.record(joint).type.variable_kinds
    return [float(np.degrees(v)) if k == "angle" else float(v / length_unit_m) for v, k in zip(values, kinds)]


def from_deck_units(model: Model, joint: str, values: list[float], length_unit_m: float) -> np.ndarray:
    """Joint variables deck units -> SI."""
    kinds = model.record(joint).type.variable_kinds
    if len(values) != len(kinds):
        raise ModelError(f"joint {joint!r} has {len(kinds)} variables, got {len(values)} values")
    return np.array([np.radians(v) if k == "angle" else v * length_unit_m for v, k in zip(values, kinds)])


def _joints_document(model: Model, joints: dict[str, np.ndarray], length_unit_m: float) -> dict[str, list[float]]:
    return {name: to_deck_units(model, name, np.atleast_1d(val), length_unit_m) for name, val in joints.items()}


def _parse_set(model: Model, items: list[str], length_unit_m: float) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for item in items or []:
        if "=" not in item:
            raise ModelError(f"--set expects JOINT=VALUE[,VALUE...], got {item!r}")
        name, text = item.split("=", 1)
        try:
            vals = [float(x) for x in text.split(",")]
        except ValueError:
            raise ModelError(f"--set {name}: not a number in {text!r}") from None
        out[name.strip()] = from_deck_units(model, name.strip(), vals, length_unit_m)
    return out


def cmd_mobility(args: argparse.Namespace) -> int:
    deck, model = _load(args)
    closed = close_loops(model)
    closed.raise_if_failed()
    tol = deck.tolerances.get("SYSTEM")     # IMP's ZERO(SYSTEM): the rank tolerance that counts the DOF
    mob = mobility(model, closed.q, MobilityOptions(rank_rtol=tol.value) if tol else None)
    doc = mob.as_dict()
    doc["closure_iterations"] = closed.iterations
    doc["deck"] = str(args.deck)
    if args.json:
        emit_json(doc)
    else:
        print(f"{model.name}: {mob.links} links, {mob.joints} joints, {mob.loops} independent loops")
        for k, loop in enumerate(mob.loop_joints, 1):
            print(f"  loop {k}: {' - '.join(loop)}")
        print(f"Grubler-Kutzbach spatial count: {mob.grubler_spatial}"
              + (f", planar count: {mob.grubler_planar}" if mob.grubler_planar is not None else ""))
        print(f"mobility (rank-based): {mob.mobility}, finite: {mob.finite_mobility}, "
              f"redundant constraints: {mob.redundant_constraints}, idle freedoms: {mob.idle_freedoms}"
              + (" [SINGULAR]" if mob.singular else ""))
        print(f"closure residual {mob.closure_residual:.2e} after {closed.iterations} iterations")
    return 0


def cmd_position(args: argparse.Namespace) -> int:
    deck, model = _load(args)
    unit = args.length_unit
    fixed = _parse_set(model, args.set, unit)
    if args.sweep:
        joint, start, stop, step = args.sweep[0], *map(float, args.sweep[1:])
        if step == 0 or (stop - start) * step < 0:
            raise ModelError(f"--sweep {joint}: STEP must be non-zero and point from START to STOP")
        n = int(np.floor((stop - start) / step + 1e-9)) + 1
        vals_deck = start + step * np.arange(n)
        values = np.array([from_deck_units(model, joint, [v], unit)[0] for v in vals_deck])
        res = sweep(model, joint, values.tolist(), fixed_inputs=fixed, backend=getattr(args, "backend", "auto"))
        series = res.joints
        doc = {
            "status": res.status.value, "iterations": res.iterations.tolist(),
            "residual": float(np.max(res.residual_norm)) if res.residual_norm.size else None,
            "residuals": res.residual_norm.tolist(), "sweep_joint": joint,
            "values": [to_deck_units(model, joint, np.array([v]), unit)[0] for v in res.values],
            "joints": {name: [to_deck_units(model, name, row, unit) for row in arr] for name, arr in series.items()},
            "stopped_at": None if res.stopped_at is None else to_deck_units(model, joint, np.array([res.stopped_at]), unit)[0],
            "reason": res.reason, **backend_fields(res),
        }
        ok = res.completed
        if not args.json:
            print(f"sweep of {joint}: {len(res.values)} positions, status {res.status.value}; {res.reason}")
            names = list(series)
            print("  ".join(f"{n:>12s}" for n in names))
            for k in range(len(res.values)):
                print("  ".join(f"{to_deck_units(model, n, series[n][k], unit)[0]:12.5f}" for n in names))
    else:
        res1 = close_loops(model, inputs=fixed, backend=getattr(args, "backend", "auto"))
        doc = {"status": res1.status.value, "iterations": res1.iterations, "residual": res1.residual_norm,
               "worst_loop": res1.worst_loop, "message": res1.message,
               "joints": _joints_document(model, res1.joints, unit), **backend_fields(res1)}
        ok = res1.converged
        if not args.json:
            print(f"closure {res1.status.value} in {res1.iterations} iterations, residual {res1.residual_norm:.2e}")
            for name, vals in doc["joints"].items():
                print(f"  {name:12s} " + " ".join(f"{v:12.5f}" for v in vals))
    if args.json:
        emit_json(doc)
    return 0 if ok else 1


def cmd_run(args: argparse.Namespace) -> int:
    from .analysis.deck_runner import run_deck
    from .io.imp import read_deck
    deck = read_deck(args.deck, length_unit_m=args.length_unit, force_unit_N=args.force_unit)

    with Progress("run", "positions", quiet=args.quiet) as progress:
        result = run_deck(deck, progress=progress)
    doc = result.as_dict()
    if args.json:
        emit_json(doc)
    else:
        print(result.summary() if hasattr(result, "summary") else dumps_json(doc))
    return 0 if doc.get("status", "converged") == "converged" else 1


def _parse_ic(deck: Any, items: list[str]) -> dict[str, Any]:
    """``--ic JOINT=POS[,VEL][;POS,VEL...]`` (deck units; NONE allowed) -> SI initial conditions."""
    from .io.imp import initial_condition_to_si
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ModelError(f"--ic expects JOINT=POS[,VEL], got {item!r}")
        name, text = (x.strip() for x in item.split("=", 1))
        vals: list[float | None] = []
        for tok in text.replace(";", ",").split(","):
            tok = tok.strip()
            if tok.upper() == "NONE":
                vals.append(None)
                continue
            try:
                x = float(tok)
            except ValueError:
                raise ModelError(f"--ic {name}: not a number in {text!r}") from None
            if not np.isfinite(x):
                raise ModelError(f"--ic {name}: values must be finite, got {text!r}")
            vals.append(x)
        joint = deck.linkage.joint(name)
        out[name] = initial_condition_to_si(joint, vals, deck.length_unit_m)
    return out


def _ic_document(deck: Any, ics: dict[str, Any]) -> dict[str, Any]:
    from .io.imp import joint_from_si
    L = deck.length_unit_m
    out: dict[str, Any] = {}
    for name, (pos, vel) in ics.items():
        j = deck.linkage.joint(name)

        def conv(vals: list[float | None], rates: bool, j: Any = j) -> list[float | None]:
            out_vals: list[float | None] = []
            for k, v in enumerate(vals):
                full = [0.0] * len(vals)
                if v is not None:
                    full[k] = v
                out_vals.append(None if v is None else float(joint_from_si(j, full, L, rates=rates)[k]))
            return out_vals
        out[name] = {"positions": conv(list(pos), False),
                     "velocities": None if vel is None else conv(list(vel), True)}
    return out


def _csv_rows(doc: dict[str, Any]) -> tuple[list[str], list[list[Any]]]:
    """Columns: t_s, joint variables, joint rates (``d/dt JOINT``), element forces
    (``force JOINT``), contact forces (``contact PAIR``), energy_J."""
    def cols(prefix: str, name: str, first: Any) -> list[str]:
        if isinstance(first, list) and len(first) != 1:
            return [f"{prefix}{name}[{k}]" for k in range(len(first))]
        return [f"{prefix}{name}"]

    def flat(x: Any) -> list[Any]:
        return ["" if v is None else v for v in x] if isinstance(x, list) else ["" if x is None else x]

    n = len(doc["t_s"])
    header = ["t_s"]
    series: list[list[list[Any]]] = []
    for prefix, table in (("", doc["joints"]), ("d/dt ", doc["velocities"]), ("force ", doc["element_forces"])):
        for name, s in table.items():
            if s:
                header += cols(prefix, name, s[0])
                series.append([flat(x) for x in s])
    for name, s in doc["contact_forces"].items():
        header.append(f"contact {name}")
        series.append([[x] for x in s])
    energy = doc["energy_J"]
    header.append("energy_J")
    series.append([[""] for _ in range(n)] if energy is None else [[x] for x in energy])
    rows = [[doc["t_s"][k]] + [v for s in series for v in s[k]] for k in range(n)]
    return header, rows


def cmd_simulate(args: argparse.Namespace) -> int:
    import csv
    from .analysis.simulate import SimulationOptions, simulate
    from .analysis.deck_runner import dynamics_document, initial_state
    deck, model = _load(args)
    ics = _parse_ic(deck, args.ic) if args.ic else dict(deck.initial_conditions)
    t_end = args.t_end if args.t_end is not None else (deck.time.tfinal_s if deck.time else None)
    dt = args.dt if args.dt is not None else (deck.time.dtmin_s if deck.time else None)
    if t_end is None or dt is None:
        raise ModelError("simulate: give --t-end and --dt (the deck has no DATA TIME)")
    if not (np.isfinite(t_end) and np.isfinite(dt)) or t_end <= 0 or dt <= 0:
        raise ModelError(f"simulate: --t-end and --dt must be positive, got {t_end!r}, {dt!r}")
    every = args.output_every
    if every is None:
        every = max(1, int(round(deck.time.dtprint_s / dt))) if deck.time else 1
    if every < 1:
        raise ModelError(f"--output-every must be a positive integer, got {every}")
    q0, v0, notes = initial_state(model, deck, ics)
    opts = SimulationOptions(method=args.method, integrator=args.integrator, output_every=every)
    n_steps = int(np.ceil(t_end / dt - 1e-9))
    with Progress("simulate", "steps", n_steps, quiet=args.quiet or n_steps < 200) as progress:
        res = simulate(model, q0, v0, t_end, dt, opts, progress=progress, backend=getattr(args, "backend", "auto"))
    doc = dynamics_document(deck, model, res)
    doc.update(backend_fields(res))
    doc.update({"deck": str(args.deck), "t_end_s": float(t_end), "dt_s": float(dt), "output_every": every,
                "initial_conditions": _ic_document(deck, ics), "notes": list(notes)})
    if args.csv:
        header, rows = _csv_rows(doc)
        with open(args.csv, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)
    if args.json:
        emit_json(doc)
    else:
        print(f"{model.name}: {res.method}"
              + ("" if res.method == "newmark" else f" + {res.integrator}")
              + f", {res.steps} steps of {dt:g} s to {t_end:g} s: {res.status.value} ({res.message})")
        print(f"wall time {res.wall_time_s:.3f} s, {res.function_evaluations} evaluations, "
              f"max closure residual {res.max_closure_residual:.2e}")
        names = list(doc["joints"])
        print(f"{'t [s]':>10s}  " + "  ".join(f"{n:>12s}" for n in names))
        stride = max(1, len(doc["t_s"]) // 20)
        for k in range(0, len(doc["t_s"]), stride):
            print(f"{doc['t_s'][k]:10.4f}  " + "  ".join(f"{doc['joints'][n][k][0]:12.5f}" for n in names))
        if args.csv:
            print(f"time history written to {args.csv}")
    return 0 if res.converged else 1


def _held_start(deck: Any, model: Model, items: list[str], unit: float) -> dict[str, np.ndarray]:
    """The deck's inputs at their start values, then the ``--set`` values (deck units)."""
    from .analysis.deck_runner import start_inputs
    held = start_inputs(deck)
    held.update(_parse_set(model, items, unit))
    return held


def cmd_statics(args: argparse.Namespace) -> int:
    from .analysis.statics import static_forces
    from .analysis.deck_runner import statics_document
    deck, model = _load(args)
    held = _held_start(deck, model, args.set, args.length_unit)
    closed = close_loops(model, inputs=held).raise_if_failed()
    inputs = list(held)
    res = static_forces(model, closed.q, inputs)
    doc = statics_document(deck, model, res)
    doc["inputs"] = inputs
    if args.json:
        emit_json(doc)
    else:
        print(f"static forces: {res.status.value}, residual {res.residual:.2e}; {res.message}")
        for n, vals in doc["input_forces"].items():
            print(f"  input {n:10s} " + " ".join(_fmt(v) for v in vals))
        for n, r in doc["reactions"].items():
            print(f"  {n:10s} force " + " ".join(_fmt(v) for v in r["force"])
                  + "  moment " + " ".join(_fmt(v) for v in r["moment"]))
        for n, e in doc["elements"].items():
            force = e["force"] if isinstance(e["force"], list) else [e["force"]]
            print(f"  {n:14s} {e['kind']:12s} " + " ".join(_fmt(v) for v in force))
    return 0 if res.converged else 1


def _fmt(v: float | None) -> str:
    return "        ????" if v is None else f"{v:12.5g}"


def cmd_equilibrium(args: argparse.Namespace) -> int:
    from .analysis.equilibrium import equilibrium
    from .analysis.deck_runner import equilibrium_document
    deck, model = _load(args)
    held = _held_start(deck, model, args.set, args.length_unit)
    design = close_loops(model).raise_if_failed()
    res = equilibrium(model, design.q, held)
    doc = equilibrium_document(deck, model, res)
    if args.json:
        emit_json(doc)
    else:
        print(f"equilibrium {res.status.value} in {res.iterations} iterations, residual "
              f"{res.residual:.2e}, {res.stability}; {res.message}")
        for name, vals in doc["joints"].items():
            print(f"  {name:12s} " + " ".join(f"{v:12.5f}" for v in vals))
    return 0 if res.converged else 1


def cmd_modes(args: argparse.Namespace) -> int:
    from .analysis.equilibrium import equilibrium
    from .analysis.modes import natural_frequencies
    from .analysis.deck_runner import modes_document
    deck, model = _load(args)
    held = _held_start(deck, model, args.set, args.length_unit)
    closed = close_loops(model, inputs=held).raise_if_failed()
    q, where = closed.q, "start"
    if deck.mode == "static" or args.at_equilibrium:
        eq = equilibrium(model, closed.q, held).raise_if_failed()
        q, where = eq.q, "equilibrium"
    res = natural_frequencies(model, q, list(held))
    doc = modes_document(res)
    doc["position"] = where
    doc["joints"] = _joints_document(model, {n: v for n, v in _joint_values(model, q).items()},
                                     args.length_unit)
    if args.json:
        emit_json(doc)
    else:
        print(f"modes at the {where} position: {res.status.value}; {res.message}")
        for f, z in zip(doc["frequencies_hz"], doc["damping_ratios"]):
            print(f"  {f:12.6g} Hz  ({2 * np.pi * f:12.6g} rad/s)  damping ratio {z:.4g}")
    return 0 if res.status.value == "converged" else 1


def _joint_values(model: Model, q: np.ndarray) -> dict[str, np.ndarray]:
    from .constraints import joint_values
    return joint_values(model, q)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("deck", help="IMP-style input deck (.imp)")
    p.add_argument("--length-unit", type=float, default=1.0, metavar="M",
                   help="metres per deck length unit (default 1: the deck is in metres; 0.0254 for inches)")
    p.add_argument("--force-unit", type=float, default=1.0, metavar="N",
                   help="newtons per deck force unit (default 1; 4.44822 for lbf)")
    add_json_option(p)


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("mobility", help="topology, Grubler count and rank-based mobility of a deck")
    _common(p)
    p.set_defaults(func=cmd_mobility)
    p = sub.add_parser("position", help="close the loops of a deck (optionally holding joints, or sweeping one)")
    _common(p)
    p.add_argument("--set", action="append", default=[], metavar="JOINT=VALUE",
                   help="hold a joint (degrees / deck length units; several values comma-separated)")
    p.add_argument("--sweep", nargs=4, metavar=("JOINT", "START", "STOP", "STEP"),
                   help="sweep a one-variable joint from START to STOP by STEP (degrees / deck units)")
    add_backend_option(p)
    p.set_defaults(func=cmd_position)
    p = sub.add_parser("run", help="do what the deck's own statements ask (EXECUTE, PRINT, LIST)")
    _common(p)
    add_quiet_option(p)
    p.set_defaults(func=cmd_run)
    set_help = ("hold a joint (degrees / deck length units; several values comma-separated); the "
                "deck's DATA POSITION joints are held at their start values")
    p = sub.add_parser("statics", help="static joint reactions, input and element forces at the "
                       "start position of a deck")
    _common(p)
    p.add_argument("--set", action="append", default=[], metavar="JOINT=VALUE", help=set_help)
    p.set_defaults(func=cmd_statics)
    p = sub.add_parser("equilibrium", help="static equilibrium of a deck's springs, ligaments, "
                       "loads and weights (inputs held)")
    _common(p)
    p.add_argument("--set", action="append", default=[], metavar="JOINT=VALUE", help=set_help)
    p.set_defaults(func=cmd_equilibrium)
    p = sub.add_parser("modes", help="natural frequencies and damping ratios (inputs held)")
    _common(p)
    p.add_argument("--set", action="append", default=[], metavar="JOINT=VALUE", help=set_help)
    p.add_argument("--at-equilibrium", action="store_true",
                   help="find the equilibrium first (default when the deck says FIND EQUILIB)")
    p.set_defaults(func=cmd_modes)
    from .analysis.simulate import INTEGRATORS, METHODS
    p = sub.add_parser("simulate", help="time history of a deck's motion (newmark, ede or mde)")
    _common(p)
    p.add_argument("--t-end", type=float, default=None, metavar="T",
                   help="end time [s] (default: DATA TIME tfinal)")
    p.add_argument("--dt", type=float, default=None, metavar="DT",
                   help="time step [s] (default: DATA TIME dtmin; output interval of the adaptive integrator)")
    p.add_argument("--method", choices=METHODS, default="newmark", help="formulation (default newmark)")
    p.add_argument("--integrator", choices=INTEGRATORS, default="rk4",
                   help="integrator of ede / mde (default rk4; newmark ignores it)")
    p.add_argument("--ic", action="append", default=[], metavar="JOINT=POS[,VEL]",
                   help="initial position [deg | length] and velocity [rad/s | length/s] of a joint "
                        "(several variables: POS,VEL;POS,VEL; NONE allowed); replaces the deck's DATA IC")
    p.add_argument("--output-every", type=int, default=None, metavar="N",
                   help="keep every N-th step (default: DATA TIME dtprint / dt, else 1)")
    p.add_argument("--csv", metavar="FILE", help="write the time history, one row per output time")
    add_backend_option(p)
    add_quiet_option(p)
    p.set_defaults(func=cmd_simulate)
