"""Backend choice of the analyses (``backend=`` on simulate, close_loops, sweep, equilibrium and
natural_frequencies), in the spirit of qpsolvers' ``solver=``: one named argument, a documented
default, the backend that actually ran recorded on the result.

* ``"auto"`` (default): the compiled functions where the tracer covers the model and the
  options, else the Python backend, with a one-line message naming what is not covered (on the
  result's ``backend_message`` and as a :class:`BackendWarning`). The compiled functions run on
  CasADi's SX virtual machine, which starts at once (a model's functions build in 0.02-0.6 s);
  once an analysis of a model (its kind and the options that select its functions: the held
  inputs, the elements, the method) has spent :func:`auto_c_after_s` seconds on the virtual
  machine in this process (default 2 s; ``$ARTHROLAB_AUTO_C_AFTER_S``, ``never`` to stay on it)
  and a C compiler works, it runs on generated C from the next call on (compiled once, 0.6-6 s
  per function, then cached on disk). Analyses that each build new functions (equilibria under
  a new extra load every time, a new model every sample) stay on the virtual machine. The
  virtual machine and the generated C evaluate the same operations in the same order: their
  results are identical to the bit, only the time differs;
* ``"python"``: the reference implementation (numpy and Pinocchio);
* ``"compiled"``: the compiled functions on the SX virtual machine (raises
  :class:`~linkage.UnsupportedModelError` where the tracer does not cover the model);
* ``"compiled-c"``: the compiled functions as generated C in a shared library (built once per
  model and cached on disk, :mod:`.codegen`); without a C compiler, or with one that fails on a
  one-line test function, the SX virtual machine with a message.

Results record ``backend`` as ``"python"``, ``"compiled-vm"`` or ``"compiled-c"``.
"""
from __future__ import annotations

import argparse
import functools
import math
import os
import warnings
from dataclasses import dataclass
from typing import Any

from ..compiled import Data, Model
from ..exceptions import SolverNotFoundError, UnsupportedModelError, UsageError
from .support import unsupported_reason

BACKENDS = ("auto", "python", "compiled", "compiled-c")
#: environment variable: seconds of virtual-machine time before "auto" moves an analysis to C
C_AFTER_ENV = "ARTHROLAB_AUTO_C_AFTER_S"
#: its default [s]: of the order of a C compilation (0.6-6 s per function), the rule of
#: renting until the rent equals the price: an analysis that stops right after the switch pays
#: at most its VM time again plus the compilation (once per machine: the libraries are cached
#: on disk); one that goes on runs 5x faster (a 14-link closure: 138 us on the VM, 27 us as C)
DEFAULT_C_AFTER_S = 2.0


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


def auto_c_after_s() -> float:
    """Seconds of time an analysis of a model spends on the SX virtual machine, in this
    process, before the "auto" backend runs it as generated C (``inf``: never); from
    ``$ARTHROLAB_AUTO_C_AFTER_S`` (a number >= 0, or ``never``), default
    :data:`DEFAULT_C_AFTER_S`.

    Raises
    ------
    UsageError
        The variable is set to something else."""
    return _parse_c_after(os.environ.get(C_AFTER_ENV))


@functools.lru_cache(maxsize=8)
def _parse_c_after(raw: str | None) -> float:
    text = (raw or "").strip().lower()
    if not text:
        return DEFAULT_C_AFTER_S
    if text == "never":
        return math.inf
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not value >= 0.0:
        raise UsageError(f"${C_AFTER_ENV}={raw!r}: expected seconds >= 0 or 'never'")
    return value


@functools.lru_cache(maxsize=8)
def _compiler_failure(compiler: str) -> str | None:
    """Why ``compiler`` cannot build and load a one-line generated function, or None if it can
    (tried once per process and compiler)."""
    import casadi as ca

    from .codegen import CodegenError, compile_function
    x = ca.SX.sym("x")
    try:
        probe, _, _ = compile_function(ca.Function("arthrolab_probe", [x], [2.0 * x]))
        value = float(probe(1.5))
    except (CodegenError, OSError, RuntimeError) as exc:
        return " ".join(str(exc).split())
    return None if value == 3.0 else f"the test function returned {value!r}, not 3.0"


#: compilers that "auto" has warned about (once per process each)
_WARNED_COMPILERS: set[str] = set()


def _compiler_works(compiler: str, *, warn_for_auto: bool = False) -> bool:
    """Whether ``compiler`` works (:func:`_compiler_failure`); with ``warn_for_auto``, a failure is
    warned about once per process."""
    failure = _compiler_failure(compiler)
    if failure is not None and warn_for_auto and compiler not in _WARNED_COMPILERS:
        _WARNED_COMPILERS.add(compiler)
        warnings.warn(f"auto backend: the C compiler {compiler} failed on a test function ({failure}); "
                      "the compiled functions stay on the SX virtual machine", BackendWarning, stacklevel=4)
    return failure is None


def _auto_execution(model: Model, signature: Any) -> Backend:
    """"auto" on a covered model: the virtual machine, or C once the analysis ``signature`` has
    earned it."""
    from .runtime import vm_seconds
    if signature is None or vm_seconds(model, signature) < auto_c_after_s():
        return _VM
    from .codegen import find_compiler
    compiler = find_compiler()
    return _C if compiler is not None and _compiler_works(compiler, warn_for_auto=True) else _VM


def resolve_backend(model: Model, requested: str, *, kinematics_only: bool = False,
                    unsupported_option: str | None = None, stacklevel: int = 3,
                    signature: Any = None) -> Backend:
    """The backend that runs an analysis of ``model`` asked for ``requested``.

    ``kinematics_only``: the analysis uses only the model's joints and surfaces (closure,
    sweeps), so unsupported force elements do not matter; ``unsupported_option``: an option of
    the analysis that the compiled path does not implement (named in the message);
    ``stacklevel``: of the :class:`BackendWarning` (3: the caller of the analysis);
    ``signature``: the analysis whose virtual-machine time decides "auto" between the virtual
    machine and C (:func:`linkage.compiled_fns.runtime.add_vm_time`; None: the virtual machine).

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
        compiler = find_compiler()
        if compiler is None:
            message = "no C compiler found: the compiled functions ran on the SX virtual machine"
        elif not _compiler_works(compiler):
            message = (f"the C compiler {compiler} failed on a test function ({_compiler_failure(compiler)}): "
                       "the compiled functions ran on the SX virtual machine")
        else:
            return _C
        warnings.warn(message, BackendWarning, stacklevel=stacklevel)
        return Backend("compiled-vm", "vm", message)
    if requested == "auto":
        return _auto_execution(model, signature)
    return _VM


def resolve_backend_in(data: Data, requested: str, *, kinematics_only: bool = False,
                       unsupported_option: str | None = None, signature: Any = None) -> Backend:
    """:func:`resolve_backend` for ``data.model``, kept in the workspace once it resolves to
    compiled functions (the model does not change, and the look-up of a C compiler is then not
    repeated by every analysis of a loop of analyses)."""
    key = ("backend", requested, kinematics_only, unsupported_option, signature)
    hit: Backend | None = data.buffers.get(key)
    if hit is None:
        hit = resolve_backend(data.model, requested, kinematics_only=kinematics_only,
                              unsupported_option=unsupported_option, stacklevel=4, signature=signature)
        if hit.compiled:
            data.buffers[key] = hit
    elif requested == "auto" and hit is _VM:
        hit = _auto_execution(data.model, signature)          # (it may have earned C since)
        if hit is _C:
            data.buffers[key] = hit
    return hit


def add_backend_option(parser: "argparse.ArgumentParser") -> None:
    """``--backend {auto,python,compiled,compiled-c}`` of a command-line analysis."""
    parser.add_argument("--backend", choices=BACKENDS, default="auto",
                        help="numerics: auto (compiled where supported, else python; generated C once an "
                             "analysis has used 2 s on the SX virtual machine), python, compiled (SX virtual "
                             "machine) or compiled-c (generated C, cached) (default auto)")


def backend_fields(result: Any) -> dict[str, Any]:
    """The ``backend``, ``build_time_s``, ``wall_time_s`` (the analysis alone) and
    ``backend_message`` of a result, for a JSON document."""
    return {"backend": getattr(result, "backend", "python"),
            "build_time_s": float(getattr(result, "build_time_s", 0.0)),
            "wall_time_s": float(getattr(result, "wall_time_s", 0.0)),
            "backend_message": getattr(result, "backend_message", "")}


__all__ = ["BACKENDS", "C_AFTER_ENV", "DEFAULT_C_AFTER_S", "Backend", "BackendWarning", "auto_c_after_s",
           "resolve_backend", "resolve_backend_in", "add_backend_option", "backend_fields"]
