"""Helpers for logged signals (time-stamped rows from Drake's loggers)."""

from __future__ import annotations

import numpy as np


def unique_times(time_s: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Drop repeated sample times (a logger may write two rows at one instant), keeping the first."""
    time_s = np.asarray(time_s, dtype=float)
    keep = np.concatenate([[True], np.diff(time_s) > 0]) if time_s.size else np.zeros(0, dtype=bool)
    return (time_s[keep], *(np.asarray(a)[keep] for a in arrays))
