"""The config dataclasses' base and their field checks (errors name ``Class.field``).

Every YAML-loadable config is a plain ``@dataclasses.dataclass`` deriving from
:class:`Config` and states its rules in ``check()``. They run when the object is built
in Python; Drake's ``yaml_load_typed`` instead builds defaults and assigns fields one by
one, so a loader defers them (:func:`deferred`) and then runs :func:`check_all` once, on
the finished tree, innermost first, each error prefixed with the field's dotted path
(``controller.planner: PlannerSettings.num_samples must be ...``).
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import math
from collections.abc import Iterator

_DEFERRED = contextvars.ContextVar("primpc_config_checks_deferred", default=False)


class Config:
    """Base of the config dataclasses: ``check()`` at construction unless deferred."""

    def __post_init__(self) -> None:
        if not _DEFERRED.get():
            self.check()

    def check(self) -> None:
        """Raise ``ValueError`` naming ``Class.field`` for a value this config refuses."""


REQUIRED = {"required": True}  # field metadata: a YAML document must give this key


def required(default: object = None, *, default_factory=None) -> dataclasses.Field:
    """A field YAML must set. The default only exists because Drake's loader builds a
    default object before it assigns fields; the document check refuses its absence."""
    if default_factory is not None:
        return dataclasses.field(default_factory=default_factory, metadata=REQUIRED)
    return dataclasses.field(default=default, metadata=REQUIRED)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Construct configs without checking them (a loader filling fields one by one)."""
    token = _DEFERRED.set(True)
    try:
        yield
    finally:
        _DEFERRED.reset(token)


def _nested(config: object, path: str):
    """(value, dotted path) of each field of the dataclass ``config``, with list items
    (``path.field[i]``) and map values (``path.field.key``) in place of their containers."""
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        here = f"{path}.{field.name}" if path else field.name
        if isinstance(value, list | tuple):
            yield from ((item, f"{here}[{i}]") for i, item in enumerate(value))
        elif isinstance(value, dict):
            yield from ((item, f"{here}.{key}") for key, item in value.items())
        else:
            yield value, here


def check_all(config: object, path: str = "") -> None:
    """Run ``check()`` on ``config`` and every config inside it (fields, list items, map
    values), innermost first; a ``ValueError`` is re-raised prefixed with its dotted path."""
    if not dataclasses.is_dataclass(config) or isinstance(config, type):
        return
    for value, here in _nested(config, path):
        check_all(value, here)
    if isinstance(config, Config):
        try:
            config.check()
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}" if path else str(exc)) from None


def length(owner: object, name: str, size: int) -> None:
    """The named field is a list of ``size`` finite numbers."""
    value = getattr(owner, name)
    label = f"{type(owner).__name__}.{name}"
    if not isinstance(value, list | tuple) or len(value) != size:
        raise ValueError(f"{label} must be a list of {size} numbers, got {value!r}")
    for item in value:
        if isinstance(item, bool) or not isinstance(item, int | float) or not math.isfinite(item):
            raise ValueError(f"{label} must be a list of {size} finite numbers, got {value!r}")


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


def non_empty_text(owner: object, *names: str) -> None:
    """Each named field is a non-empty string (a channel, a body name)."""
    for name in names:
        value = getattr(owner, name)
        if not isinstance(value, str) or not value:
            raise ValueError(f"{type(owner).__name__}.{name} must be a non-empty string, got {value!r}")


def one_of(owner: object, name: str, choices: tuple[str, ...]) -> None:
    value = getattr(owner, name)
    if value not in choices:
        raise ValueError(f"{type(owner).__name__}.{name} must be one of {list(choices)}, got {value!r}")


def within(owner: object, name: str, low: float, high: float, unit: str = "") -> None:
    """The named field is a finite number in [low, high] (``unit`` words the bound)."""
    if not low <= _number(owner, name) <= high:
        raise ValueError(
            f"{type(owner).__name__}.{name} must be within [{low:g}, {high:g}]{' ' + unit if unit else ''}, "
            f"got {getattr(owner, name)!r}"
        )


def increasing(owner: object, *names: str) -> None:
    """The named fields are finite numbers, each above the one before it (a refine floor
    below its explore floor, a box's minimum below its maximum)."""
    for before, name in zip(names, names[1:]):
        if not _number(owner, before) < _number(owner, name):
            raise ValueError(
                f"{type(owner).__name__}.{name} must exceed {before} "
                f"({getattr(owner, before)!r}), got {getattr(owner, name)!r}"
            )


# -- time: every period, rate and duration of a run ------------------------------------
# What keeps a run finite and interruptible. Drake's simulator runs a run's periodic
# events without returning to Python between them, so a period far below any real
# loop's never ends a chunk (nor notices Ctrl-C).
MIN_PERIOD_S = 1e-4  # 0.1 ms (10 kHz): faster than any loop here (the hand's CAN period is 3 ms, the Franka's 1 ms)
MAX_PERIOD_S = 1.0  # a loop slower than 1 Hz sees nothing of a grasp (a dropped object falls 4.9 m in 1 s)
MIN_TIMESTEP_S = 1e-4  # a MuJoCo step: 0.1 ms is already 20x the cost of the scenes' 2 ms
MAX_TIMESTEP_S = 0.05  # 50 ms: the finger contacts (mm, ms) are lost beyond it (``primpc bench twin --timestep-ms``)
MAX_RUN_DURATION_S = 3600.0  # an hour: far beyond any experiment here (campaign trials run minutes)
MAX_LOG_ROWS = 2_000_000  # a signal's rows, held in memory until the run ends (the 46-column state: 0.7 GB)


def _in_range(owner: object, name: str, low: float, high: float, unit: str, why: str) -> None:
    value = _number(owner, name)
    if not low <= value <= high:
        raise ValueError(
            f"{type(owner).__name__}.{name} must be in [{low:g}, {high:g}] {unit} ({why}), got {getattr(owner, name)!r}"
        )


def period(owner: object, *names: str) -> None:
    """Each named field is a loop period in [MIN_PERIOD_S, MAX_PERIOD_S] seconds."""
    for name in names:
        _in_range(owner, name, MIN_PERIOD_S, MAX_PERIOD_S, "s", "a loop period: 0.1 ms to 1 s")


def timestep(owner: object, *names: str) -> None:
    """Each named field is a MuJoCo timestep in [MIN_TIMESTEP_S, MAX_TIMESTEP_S] seconds."""
    for name in names:
        _in_range(owner, name, MIN_TIMESTEP_S, MAX_TIMESTEP_S, "s", "a physics step: 0.1 ms to 50 ms")


def rate(owner: object, *names: str) -> None:
    """Each named field is a loop rate in Hz, the inverse of a :func:`period`."""
    for name in names:
        _in_range(owner, name, 1.0 / MAX_PERIOD_S, 1.0 / MIN_PERIOD_S, "Hz", "a loop rate: 1 Hz to 10 kHz")


def run_duration(owner: object, *names: str) -> None:
    """Each named field is a run's duration in (0, MAX_RUN_DURATION_S] seconds."""
    for name in names:
        positive(owner, name)
        _in_range(owner, name, 0.0, MAX_RUN_DURATION_S, "s", "a run of at most an hour")


def delay(owner: object, *names: str) -> None:
    """Each named field is a delay (a latency, a phase offset) in [0, MAX_PERIOD_S] seconds."""
    for name in names:
        _in_range(owner, name, 0.0, MAX_PERIOD_S, "s", "a delay of a loop: 0 to 1 s")


def _timing_rule(name: str):
    """The bound a field's name (units in the names) gives it, or None."""
    if name in ("latency_s", "offset_s") or name.endswith(("_latency_s", "_offset_s")):
        return delay
    if name == "timestep_s" or name.endswith("_timestep_s"):
        return timestep
    if name == "period_s" or name.endswith("_period_s"):
        return period
    if name.endswith("_hz"):
        return rate
    return None


def check_timing(config: object, path: str = "") -> None:
    """Every period (``*period_s``), MuJoCo timestep (``timestep_s``), rate (``*_hz``) and
    delay (``*latency_s``, ``*offset_s``) anywhere in the config tree ``config`` within its
    bound (:func:`period`, :func:`timestep`, :func:`rate`, :func:`delay`), found by the
    field's name: one rule for every loop
    of a run, its configs' own ``check`` adding what is particular to them. Null fields
    (unset options) are skipped. Errors name the field's dotted path."""
    if not dataclasses.is_dataclass(config) or isinstance(config, type):
        return
    for field in dataclasses.fields(config):
        rule, value = _timing_rule(field.name), getattr(config, field.name)
        if rule is not None and value is not None and not dataclasses.is_dataclass(value):
            try:
                rule(config, field.name)
            except ValueError as exc:
                raise ValueError(f"{path}: {exc}" if path else str(exc)) from None
    for value, here in _nested(config, path):
        check_timing(value, here)
