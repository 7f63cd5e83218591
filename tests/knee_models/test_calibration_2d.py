"""The cruciate calibration of the 1993 set (knee_models.calibration_2d), rerun along the set's own
passive path: a fixed point of path and shifts, the crossing point brought to the contact normal,
and the PCL condition that no shift can meet along a rollback path."""
from __future__ import annotations

import numpy as np
import pytest

import linkage as lk
from knee_models import calibration_2d as C
from knee_models import engin_2d as E

FLEXIONS = C.CALIBRATION_FLEXIONS_DEG


@pytest.fixture(scope="module")
def calibrated_path():
    return C.passive_contact_path(E.ENGIN_TUMER_1993.ligaments, FLEXIONS)


def test_the_1993_shifts_are_a_fixed_point_of_path_and_grid_search(calibrated_path):
    """Along the calibrated set's own passive path, the grid search (here on the grid values next to
    the shifts) returns the shifts that made that path."""
    rec = E.ENGIN_TUMER_1993.calibration
    assert rec is not None
    best = C.grid_search(E.SCHUTTE_2D_LIGAMENTS, FLEXIONS, calibrated_path, (-0.008, -0.006, 0.006, 0.008))
    assert best is not None and best[1] == dict(rec.shifts_m)


def test_calibration_brings_the_crossing_point_to_the_contact_normal_and_keeps_the_acl_lengthening(calibrated_path):
    d0, _, _ = C.cruciate_crossing_offsets(E.SCHUTTE_2D_LIGAMENTS, FLEXIONS, calibrated_path)
    d1, la, lp = C.cruciate_crossing_offsets(E.ENGIN_TUMER_1993.ligaments, FLEXIONS, calibrated_path)
    assert np.sqrt(np.mean(d1 ** 2)) < 0.5 * np.sqrt(np.mean(d0 ** 2))
    assert np.max(np.abs(d1)) < 0.006                      # within 6 mm of the normal at every flexion (5.2 at 0 deg)
    assert la[0] > la[-1]                                   # ACL longer in extension (seed 001)
    assert lp[0] > lp[-1]                                   # the PCL too: the finding that does not reproduce


def test_no_shift_makes_the_pcl_shorten_on_extension_along_the_passive_path():
    ends = (0.0, 25.0, 55.0)                                # the length conditions compare 0 and 55 deg
    path = C.passive_contact_path(E.SCHUTTE_2D_LIGAMENTS, ends)
    assert np.all(np.diff(path) < 0)                        # a rollback path
    coarse = (-0.008, 0.0, 0.008)
    assert C.grid_search(E.SCHUTTE_2D_LIGAMENTS, ends, path, coarse, require_pcl_shortening=True) is None
    assert C.grid_search(E.SCHUTTE_2D_LIGAMENTS, ends, path, coarse) is not None
    with pytest.raises(lk.ModelError, match="no grid point"):
        C.calibrate_cruciates(grid_m=coarse, flexions_deg=ends, require_pcl_shortening=True, max_rounds=1)
