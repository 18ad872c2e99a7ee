"""Helpers for logged signals (time-stamped rows from Drake's loggers)."""

from __future__ import annotations

import numpy as np


def unique_times(time_s: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Drop repeated sample times (a logger may write two rows at one instant), keeping the first."""
    time_s = np.asarray(time_s, dtype=float)
    keep = np.concatenate([[True], np.diff(time_s) > 0]) if time_s.size else np.zeros(0, dtype=bool)
    return (time_s[keep], *(np.asarray(a)[keep] for a in arrays))


def _bool_or_float(values) -> np.ndarray:
    values = np.asarray(values)
    return values if values.dtype == bool else values.astype(float)


def checked_log(time_s, **series) -> tuple[np.ndarray, ...]:
    """``time_s`` and the named ``series`` of one trial's log as 1-D arrays of one length
    (bool series, drop flags, stay bool; the rest float and finite), nonempty, the time
    strictly increasing; a one-line ``ValueError`` naming them otherwise. Returns (time,
    *series) in order."""
    t = np.asarray(time_s, dtype=float)
    arrays = {name: _bool_or_float(v) for name, v in series.items()}
    if not (t.ndim == 1 and all(a.ndim == 1 and a.size == t.size for a in arrays.values())):
        shapes = ", ".join(str(a.shape) for a in (t, *arrays.values()))
        raise ValueError(f"{', '.join(['time_s', *arrays])} must be 1-D of one length, got {shapes}")
    if t.size == 0:
        raise ValueError("time_s: empty log")
    floats = {"time_s": t, **{name: a for name, a in arrays.items() if a.dtype != bool}}
    if not all(np.all(np.isfinite(a)) for a in floats.values()):
        raise ValueError(f"{' / '.join(floats)} contain NaN or inf")
    if np.any(np.diff(t) <= 0):
        raise ValueError("time_s must be strictly increasing")
    return (t, *arrays.values())
