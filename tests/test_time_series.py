"""A trial log is checked once, in one place, before any metric reads it."""

import numpy as np
import pytest

from primpc_drake.core.time_series import checked_log, unique_times


def test_checked_log_keeps_drop_flags_bool_and_the_rest_float():
    t, psi, dropped = checked_log([0, 1, 2], psi_rad=[0, 1, 2], dropped=np.array([False, False, True]))
    assert t.dtype == psi.dtype == np.float64 and dropped.dtype == bool
    assert dropped.tolist() == [False, False, True]


@pytest.mark.parametrize(
    ("time_s", "psi_rad", "message"),
    [
        ([0, 1], [0], r"time_s, psi_rad, dropped must be 1-D of one length, got \(2,\), \(1,\), \(2,\)"),
        ([], [], "time_s: empty log"),
        ([0, 1], [0, np.nan], "time_s / psi_rad contain NaN or inf"),
        ([0, 0], [0, 1], "time_s must be strictly increasing"),
    ],
)
def test_checked_log_names_what_is_wrong(time_s, psi_rad, message):
    dropped = np.zeros(len(time_s), dtype=bool)
    with pytest.raises(ValueError, match=message):
        checked_log(time_s, psi_rad=psi_rad, dropped=dropped)


def test_unique_times_keeps_the_first_row_of_a_repeated_instant():
    t, rows = unique_times(np.array([0.0, 0.1, 0.1, 0.2]), np.array([1, 2, 3, 4]))
    assert t.tolist() == [0.0, 0.1, 0.2] and rows.tolist() == [1, 2, 4]
