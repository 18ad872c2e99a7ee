"""The fault table's measuring rule: a row out of its bounds is measured once more and the
second stands, naming the first; a real regression fails both times."""

import pytest

from primpc_drake.hardware.allegro import fault_table


def _row(kind, fault_kind, detection_s, torque_off_s=None):
    return {
        "kind": kind,
        "fault_kind": fault_kind,
        "detected": fault_kind is not None,
        "detection_s": detection_s,
        "detection_bound_s": 0.013,
        "torque_off_s": torque_off_s,
        "torque_off_bound_s": 0.015,
        "torque_applied_at_exit": False,
        "malformed_counted": 3,
    }


@pytest.mark.parametrize(
    "attempts, within, note",
    [
        # a VM stall fires the watchdog during the garbage row, the second measurement is clean
        (
            [_row("garbage", "position_timeout", 0.0954, 0.0972), _row("garbage", None, None)],
            True,
            "first: position_timeout 95.4 ms",
        ),
        # garbage that really faults the driver: twice
        ([_row("garbage", "position_timeout", 0.095, 0.097)] * 2, False, "first: position_timeout 95.0 ms"),
        # in bounds the first time: measured once
        ([_row("silence", "position_timeout", 0.009, 0.010)], True, None),
    ],
)
def test_an_out_of_bounds_row_is_measured_twice_and_the_second_stands(monkeypatch, attempts, within, note):
    calls = iter(attempts)
    monkeypatch.setattr(fault_table, "measure_fault", lambda *args: dict(next(calls)))
    (row,) = fault_table.measure_fault_table(kinds=[attempts[0]["kind"]])
    assert fault_table.within_bounds(row) is within
    assert next(calls, None) is None  # every prepared attempt used, no more
    table = fault_table.format_fault_table([row])
    assert (note in table) if note else ("measured twice" not in table)
