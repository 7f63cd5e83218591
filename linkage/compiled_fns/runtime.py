"""Cache of the compiled functions of each model, and their evaluation through preallocated
buffers bound in a :class:`linkage.Data` (a ``casadi.Function`` called with numpy arguments
costs 50-110 us in conversions; through ``Function.buffer()`` a few us).

The functions of a model are built once per process and kept in :data:`FUNCTION_CACHE`, keyed
by the model's fingerprint (two identical models share them) and by the function's own key
(kind, contact mode, held inputs, ...). The cache holds only immutable ``casadi.Function``
objects; everything mutable (argument and result buffers) lives in the caller's Data.
"""
from __future__ import annotations

import threading
import time
import weakref
from collections import OrderedDict
from typing import Any, Callable, Hashable

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..compiled import Data, Model
from ..exceptions import UnsupportedModelError
from .tracer import Tracer, unsupported_reason

FloatArray = NDArray[np.float64]
Builder = Callable[["CompiledModel"], ca.Function]


class BoundFunction:
    """A ``casadi.Function`` with its argument and result buffers (numpy arrays, bound once).

    ``args[i]`` and ``res[i]`` are flat float arrays (column-major nonzeros; every output is
    dense); ``out[i]`` are views of ``res[i]``: 1-D for column vectors, 2-D for matrices (outputs
    whose name ends in ``_mat``, or with more than one column). Write the arguments in
    place (``bf.args[0][:] = q``), call :meth:`run`, read the views (copy what you keep: the next
    call overwrites them)."""

    __slots__ = ("fn", "args", "res", "out", "_buffer", "_run")

    def __init__(self, fn: ca.Function) -> None:
        self.fn = fn
        self._buffer, self._run = fn.buffer()
        self.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.res = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        # the SWIG typemap takes (buffer, size) from the one buffer argument (the stubs show both)
        for i, a in enumerate(self.args):
            self._buffer.set_arg(i, a.data)  # type: ignore[call-arg]
        for i, r in enumerate(self.res):
            self._buffer.set_res(i, r.data)  # type: ignore[call-arg]
        self.out = []
        for i, r in enumerate(self.res):
            shape = fn.size_out(i)
            matrix = shape[1] > 1 or fn.name_out(i).endswith("_mat")
            self.out.append(r.reshape(shape, order="F") if matrix else r)

    def run(self) -> None:
        self._run()

    def __call__(self, *values: Any) -> list[FloatArray]:
        """Copy ``values`` into the argument buffers, evaluate, return the shaped result views."""
        for a, x in zip(self.args, values):
            a[:] = np.ravel(x, order="F")
        self._run()
        return self.out


class BuildCosts:
    """Time spent building functions during one analysis: SX tracing and function building
    ``build_s`` [s] and C code generation and compilation ``compile_s`` [s] (0 when cached)."""

    __slots__ = ("build_s", "compile_s")

    def __init__(self) -> None:
        self.build_s = 0.0
        self.compile_s = 0.0

    @property
    def total_s(self) -> float:
        return self.build_s + self.compile_s


class CompiledModel:
    """The tracer of one model and the functions built from it (each built once, on demand;
    with ``execution="c"`` also compiled once to a shared library)."""

    def __init__(self, model: Model) -> None:
        t0 = time.perf_counter()
        self.tracer = Tracer(model)
        self.build_time_s = time.perf_counter() - t0
        self._functions: dict[tuple[Hashable, str], ca.Function] = {}
        self._lock = threading.RLock()
        self.memo: dict[Hashable, Any] = {}       # shared SX sub-expressions of the builders
        #: analysis time [s] spent on the SX virtual machine in this process, by analysis
        #: signature (kind and the options that select its functions): the "auto" backend's
        #: measure of an analysis worth compiling to C (.backend)
        self.vm_seconds: dict[Hashable, float] = {}

    def function(self, key: Hashable, builder: Builder, execution: str = "vm",
                 costs: BuildCosts | None = None) -> ca.Function:
        """The function ``key`` (built by ``builder`` the first time), on the SX virtual machine
        (``execution="vm"``) or as generated C (``"c"``); time spent is added to ``costs``."""
        fn = self._functions.get((key, execution))
        if fn is not None:
            return fn
        with self._lock:
            fn = self._functions.get((key, execution))
            if fn is not None:
                return fn
            sx = self._functions.get((key, "vm"))
            if sx is None:
                t0 = time.perf_counter()
                sx = _common_subexpressions(builder(self))
                if costs is not None:
                    costs.build_s += time.perf_counter() - t0
                self._functions[(key, "vm")] = sx
            fn = sx
            if execution == "c":
                from .codegen import compile_function
                fn, spent, _ = compile_function(sx)
                if costs is not None:
                    costs.compile_s += spent
                self._functions[(key, "c")] = fn
            return fn


def _common_subexpressions(fn: ca.Function) -> ca.Function:
    """``fn`` with its common subexpressions merged (the builders repeat pieces, e.g. one matrix
    factorised for several right-hand sides: 20-25 % fewer operations)."""
    if not fn.is_a("SXFunction"):
        return fn
    args = fn.sx_in()
    return ca.Function(fn.name(), args, ca.cse(fn.call(args)), fn.name_in(), fn.name_out())


class FunctionCache:
    """Process-wide cache of :class:`CompiledModel` objects, least recently used first out."""

    def __init__(self, max_models: int = 64) -> None:
        self.max_models = max_models
        self._by_fingerprint: OrderedDict[str, CompiledModel] = OrderedDict()
        self._by_model: weakref.WeakKeyDictionary[Model, CompiledModel] = weakref.WeakKeyDictionary()
        self._lock = threading.Lock()

    def get(self, model: Model, costs: BuildCosts | None = None) -> CompiledModel:
        """The compiled functions of ``model`` (the tracer's build time is added to ``costs``).

        Raises
        ------
        UnsupportedModelError
            If the tracer does not cover the model's joints or surfaces (its force elements
            are checked when a function that needs them is built)."""
        reason = unsupported_reason(model, kinematics_only=True)
        if reason is not None:
            raise UnsupportedModelError(f"compiled backend: {reason} is not supported")
        with self._lock:
            key = model.fingerprint
            hit = self._by_fingerprint.get(key) if key is not None else self._by_model.get(model)
            if hit is not None:
                if key is not None:
                    self._by_fingerprint.move_to_end(key)
                return hit
            cm = CompiledModel(model)
            if costs is not None:
                costs.build_s += cm.build_time_s
            if key is not None:
                self._by_fingerprint[key] = cm
                while len(self._by_fingerprint) > self.max_models:
                    self._by_fingerprint.popitem(last=False)
            else:
                self._by_model[model] = cm
            return cm

    def peek(self, model: Model) -> CompiledModel | None:
        """The compiled functions of ``model`` if they were built in this process, else None
        (nothing is built)."""
        key = model.fingerprint
        return self._by_fingerprint.get(key) if key is not None else self._by_model.get(model)

    def clear(self) -> None:
        with self._lock:
            self._by_fingerprint.clear()
            self._by_model.clear()


#: The process-wide cache (immutable functions only; see the module docstring).
FUNCTION_CACHE = FunctionCache()


def add_vm_time(model: Model, signature: Hashable, seconds: float) -> None:
    """Count ``seconds`` of analysis time on the SX virtual machine against the analysis
    ``signature`` (e.g. ``("closure", names)``) of ``model``."""
    cm = FUNCTION_CACHE.peek(model)
    if cm is not None:
        cm.vm_seconds[signature] = cm.vm_seconds.get(signature, 0.0) + seconds


def vm_seconds(model: Model, signature: Hashable) -> float:
    """Seconds of SX-virtual-machine time counted against ``signature`` of ``model``."""
    cm = FUNCTION_CACHE.peek(model)
    return 0.0 if cm is None else cm.vm_seconds.get(signature, 0.0)


def bound(data: Data, key: Hashable, builder: Builder, execution: str = "vm",
          costs: BuildCosts | None = None) -> BoundFunction:
    """The function ``key`` of ``data.model`` bound to buffers of ``data`` (made once per Data
    and execution); build and compile time spent by this call are added to ``costs``."""
    hit = data.buffers.get((key, execution))
    if hit is not None:
        return hit  # type: ignore[no-any-return]
    cm = FUNCTION_CACHE.get(data.model, costs)
    bf = BoundFunction(cm.function(key, builder, execution, costs))
    data.buffers[(key, execution)] = bf
    return bf


__all__ = ["BoundFunction", "BuildCosts", "CompiledModel", "FunctionCache", "FUNCTION_CACHE", "add_vm_time", "bound", "vm_seconds"]
