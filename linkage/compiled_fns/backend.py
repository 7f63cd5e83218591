"""Backend choice of the analyses (``backend=`` on simulate, close_loops, sweep, equilibrium and
natural_frequencies), in the spirit of qpsolvers' ``solver=``: one named argument, a documented
default, the backend that actually ran recorded on the result.

* ``"auto"`` (default): the compiled functions on CasADi's SX virtual machine where the tracer
  covers the model and the options, else the Python backend, with a one-line message naming
  what is not covered (on the result's ``backend_message`` and as a :class:`BackendWarning`);
* ``"python"``: the reference implementation (numpy and Pinocchio);
* ``"compiled"``: the compiled functions on the SX virtual machine (raises
  :class:`~linkage.UnsupportedModelError` where the tracer does not cover the model);
* ``"compiled-c"``: the compiled functions as generated C in a shared library (built once per
  model and cached on disk, :mod:`.codegen`); without a C compiler, the SX virtual machine
  with a message.

Results record ``backend`` as ``"python"``, ``"compiled-vm"`` or ``"compiled-c"``.
"""
from __future__ import annotations

import argparse
import warnings
from dataclasses import dataclass
from typing import Any

from ..compiled import Data, Model
from ..exceptions import SolverNotFoundError, UnsupportedModelError
from .support import unsupported_reason

BACKENDS = ("auto", "python", "compiled", "compiled-c")


class BackendWarning(UserWarning):
    """The requested backend could not run as asked (what ran is on the result)."""


@dataclass(frozen=True, slots=True)
class Backend:
    """What will run: ``name`` ("python", "compiled-vm", "compiled-c"), ``execution`` of the
    compiled functions ("vm" | "c", None for Python) and ``message`` (why the request was not
    honoured as asked, else "")."""

    name: str
    execution: str | None
    message: str = ""

    @property
    def compiled(self) -> bool:
        return self.execution is not None


_PYTHON = Backend("python", None)
_VM = Backend("compiled-vm", "vm")
_C = Backend("compiled-c", "c")


def resolve_backend(model: Model, requested: str, *, kinematics_only: bool = False,
                    unsupported_option: str | None = None, stacklevel: int = 3) -> Backend:
    """The backend that runs an analysis of ``model`` asked for ``requested``.

    ``kinematics_only``: the analysis uses only the model's joints and surfaces (closure,
    sweeps), so unsupported force elements do not matter; ``unsupported_option``: an option of
    the analysis that the compiled path does not implement (named in the message);
    ``stacklevel``: of the :class:`BackendWarning` (3: the caller of the analysis).

    Raises
    ------
    SolverNotFoundError
        Unknown backend name.
    UnsupportedModelError
        ``"compiled"`` / ``"compiled-c"`` asked for a model or option the tracer does not cover.
    """
    if requested not in BACKENDS:
        raise SolverNotFoundError(f"unknown backend {requested!r}; available: {list(BACKENDS)}")
    if requested == "python":
        return _PYTHON
    reason = unsupported_reason(model, kinematics_only=kinematics_only)
    if reason is not None:
        reason = f"{reason} is not supported"
    elif unsupported_option is not None:
        reason = f"{unsupported_option} is not implemented"
    if reason is not None:
        if requested != "auto":
            raise UnsupportedModelError(f"backend {requested!r}: {reason}")
        message = f"compiled backend unavailable for {model.name!r}: {reason}; the python backend ran"
        warnings.warn(message, BackendWarning, stacklevel=stacklevel)
        return Backend("python", None, message)
    if requested == "compiled-c":
        from .codegen import find_compiler
        if find_compiler() is None:
            message = "no C compiler found: the compiled functions ran on the SX virtual machine"
            warnings.warn(message, BackendWarning, stacklevel=stacklevel)
            return Backend("compiled-vm", "vm", message)
        return _C
    return _VM


def resolve_backend_in(data: Data, requested: str, *, kinematics_only: bool = False,
                       unsupported_option: str | None = None) -> Backend:
    """:func:`resolve_backend` for ``data.model``, kept in the workspace once it resolves to
    compiled functions (the model does not change, and the look-up of a C compiler is then not
    repeated by every analysis of a loop of analyses)."""
    key = ("backend", requested, kinematics_only, unsupported_option)
    hit: Backend | None = data.buffers.get(key)
    if hit is None:
        hit = resolve_backend(data.model, requested, kinematics_only=kinematics_only,
                              unsupported_option=unsupported_option, stacklevel=4)
        if hit.compiled:
            data.buffers[key] = hit
    return hit


def add_backend_option(parser: "argparse.ArgumentParser") -> None:
    """``--backend {auto,python,compiled,compiled-c}`` of a command-line analysis."""
    parser.add_argument("--backend", choices=BACKENDS, default="auto",
                        help="numerics: auto (compiled where supported, else python), python, compiled "
                             "(SX virtual machine) or compiled-c (generated C, cached) (default auto)")


def backend_fields(result: Any) -> dict[str, Any]:
    """The ``backend``, ``build_time_s``, ``wall_time_s`` (the analysis alone) and
    ``backend_message`` of a result, for a JSON document."""
    return {"backend": getattr(result, "backend", "python"),
            "build_time_s": float(getattr(result, "build_time_s", 0.0)),
            "wall_time_s": float(getattr(result, "wall_time_s", 0.0)),
            "backend_message": getattr(result, "backend_message", "")}


__all__ = ["BACKENDS", "Backend", "BackendWarning", "resolve_backend", "resolve_backend_in", "add_backend_option", "backend_fields"]
