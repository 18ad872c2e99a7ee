"""Argument checks shared by the planning core.

Every public entry point of ``primpc_drake.planning`` validates its arrays here so that
a wrong shape or a NaN fails at the call that introduced it, with a ``ValueError`` that
names the argument and the expected shape, instead of deep inside MuJoCo or numpy.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

# A shape template: ints are required sizes, None matches any size of that axis.
ShapeSpec = Sequence[int | None]


def shape_text(shape: ShapeSpec) -> str:
    """``(350, 50, None)`` -> ``"(350, 50, any)"``, for error messages."""
    parts = ["any" if n is None else str(n) for n in shape]
    return "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"


def as_float_array(name: str, value: object, shape: ShapeSpec, *, finite: bool = True) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` (None = any size), else ``ValueError``.

    Returns the input itself when it already is a float64 array (no copy), so callers
    that keep the result must copy it.
    """
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape {shape_text(shape)}") from exc
    if array.ndim != len(shape) or any(want is not None and got != want for got, want in zip(array.shape, shape)):
        raise ValueError(f"{name} must have shape {shape_text(shape)}, got {array.shape}")
    if finite and not np.all(np.isfinite(array)):
        bad = int(np.size(array) - np.count_nonzero(np.isfinite(array)))
        raise ValueError(f"{name} must be finite, got {bad} NaN/inf entries (shape {array.shape})")
    return array


def as_finite_scalar(name: str, value: object) -> float:
    """``value`` as a finite float, else ``ValueError``."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a finite number, got {value!r}") from exc
    if not np.isfinite(number):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return number


def frozen_copy(array: np.ndarray) -> np.ndarray:
    """A read-only float64 copy, for arrays held by frozen dataclasses."""
    out = np.array(array, dtype=np.float64, copy=True)
    out.flags.writeable = False
    return out


def check_increasing(name: str, times: np.ndarray) -> None:
    """Raise unless a 1-D time array is strictly increasing."""
    if times.size > 1 and not np.all(np.diff(times) > 0.0):
        raise ValueError(f"{name} must be strictly increasing, got {times}")
