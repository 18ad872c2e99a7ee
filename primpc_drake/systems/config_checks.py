"""Field checks for the systems' frozen config dataclasses: errors name ``Class.field``."""

from __future__ import annotations

import math


def _number(owner: object, name: str) -> float:
    value = getattr(owner, name)
    label = f"{type(owner).__name__}.{name}"
    if isinstance(value, bool):
        raise ValueError(f"{label} must be a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{label} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{label} must be finite, got {value!r}")
    return number


def positive(owner: object, *names: str) -> None:
    """Each named field is a finite number > 0."""
    for name in names:
        if _number(owner, name) <= 0.0:
            raise ValueError(f"{type(owner).__name__}.{name} must be > 0, got {getattr(owner, name)!r}")


def non_negative(owner: object, *names: str) -> None:
    """Each named field is a finite number >= 0."""
    for name in names:
        if _number(owner, name) < 0.0:
            raise ValueError(f"{type(owner).__name__}.{name} must be >= 0, got {getattr(owner, name)!r}")


def probability(owner: object, *names: str) -> None:
    """Each named field is in [0, 1)."""
    for name in names:
        value = _number(owner, name)
        if not 0.0 <= value < 1.0:
            raise ValueError(f"{type(owner).__name__}.{name} must be in [0, 1), got {getattr(owner, name)!r}")


def integer(owner: object, name: str, minimum: int | None = None, maximum: int | None = None) -> None:
    """The named field is an integer (within [minimum, maximum] where given)."""
    value = getattr(owner, name)
    label = f"{type(owner).__name__}.{name}"
    if isinstance(value, bool) or not isinstance(value, int | float) or int(value) != value:
        raise ValueError(f"{label} must be an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ValueError(f"{label} must be >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{label} must be <= {maximum}, got {value!r}")


def one_of(owner: object, name: str, choices: tuple[str, ...]) -> None:
    value = getattr(owner, name)
    if value not in choices:
        raise ValueError(f"{type(owner).__name__}.{name} must be one of {list(choices)}, got {value!r}")
