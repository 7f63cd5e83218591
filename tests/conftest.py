"""Shared fixtures and the global-state guard of STYLE.md section 2.9."""
from __future__ import annotations

import warnings

import numpy as np
import pytest


@pytest.fixture(scope="session", autouse=True)
def _no_global_state_leaks():
    err_before = np.geterr()
    filters_before = list(warnings.filters)
    yield
    assert np.geterr() == err_before, "a test changed numpy's error state"
    assert list(warnings.filters) == filters_before, "a test changed the warnings filters"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240607)
