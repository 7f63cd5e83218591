"""Shared fixtures and the global-state guard of STYLE.md section 2.9."""
from __future__ import annotations

import warnings

import atexit
import os
import shutil
import tempfile

import numpy as np
import pytest

# Hypothesis keeps a cache directory (./.hypothesis by default), matplotlib its configuration and
# the compiled backend its C libraries (linkage.compiled_fns.codegen): send them to temporary
# folders, removed when the test run ends.
for _variable, _prefix in (("HYPOTHESIS_STORAGE_DIRECTORY", "arthrolab-hypothesis-"), ("MPLCONFIGDIR", "arthrolab-mpl-"),
                           ("ARTHROLAB_CACHE_DIR", "arthrolab-c-cache-")):
    if _variable not in os.environ:
        os.environ[_variable] = tempfile.mkdtemp(prefix=_prefix)
        atexit.register(shutil.rmtree, os.environ[_variable], ignore_errors=True)
# "auto" keeps every model on the SX virtual machine here (it would move a model that has used 2 s
# of it to generated C, which gives the same results to the bit, after a compilation that would
# only lengthen the run); tests/linkage/test_backends.py tests that move with its own setting.
os.environ.setdefault("ARTHROLAB_AUTO_C_AFTER_S", "never")
from hypothesis import configuration as _hypothesis_configuration  # noqa: E402
from hypothesis import settings  # noqa: E402

_hypothesis_configuration.set_hypothesis_home_dir(os.environ["HYPOTHESIS_STORAGE_DIRECTORY"])

# Deterministic property tests that write nothing outside temporary folders (no example database).
settings.register_profile("arthrolab", derandomize=True, database=None, deadline=None)
settings.load_profile("arthrolab")
# Third-party modules that register warnings filters when first imported: import them before the
# guard below takes its snapshot, so that it watches only what our code and tests do.
import casadi  # noqa: F401,E402
import scipy.integrate  # noqa: F401
import scipy.interpolate  # noqa: F401
import scipy.optimize  # noqa: F401
import scipy.special  # noqa: F401
import plotly.offline  # noqa: F401,E402  (linkage.view embeds its plotly.js)


@pytest.fixture(scope="session", autouse=True)
def _no_global_state_leaks():
    err_before = np.geterr()
    filters_before = list(warnings.filters)
    yield
    assert np.geterr() == err_before, "a test changed numpy's error state"
    assert list(warnings.filters) == filters_before, "a test changed the warnings filters"


@pytest.fixture(params=["python", "compiled"])
def backend(request: pytest.FixtureRequest) -> str:
    """Each backend of the analyses in turn (linkage.compiled_fns.backend)."""
    return str(request.param)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240607)
