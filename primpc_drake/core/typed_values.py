"""A plain mapping (parsed YAML, ``--option`` values) -> a dataclass, each value checked
against its annotation, errors naming the dotted field and the value.

Used for campaign files (a list of dataclasses, which ``pydrake.common.yaml`` cannot
hold) and for task options, so a wrong type fails at the boundary with its name instead
of deep inside a cost. Fields typed with a class listed in ``delegates`` are handed, as
a sub-document, to a loader of their own (a campaign's ``base`` goes to
``diagrams.config``, so it validates exactly like ``primpc sim --config``).

Supported annotations: ``bool``, ``int``, ``float`` (finite only), ``str``,
``X | None``, nested dataclasses, ``tuple[X, ...]`` / ``tuple[X, Y, Z]`` (from YAML
lists) and ``dict[str, scalar]``.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Callable, Mapping

Delegates = Mapping[type, Callable[[object, str], object]]


def from_mapping(cls: type, document: object, path: str = "", delegates: Delegates | None = None):
    """``cls(**fields)`` from ``document``; unknown keys, missing required fields and
    ill-typed values raise ``ValueError`` naming ``path.field``."""
    delegates = delegates or {}
    where = path or "the top level"
    if not isinstance(document, Mapping):
        raise ValueError(f"{where}: expected a mapping of {cls.__name__} fields, got {document!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(document) - set(fields))
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown} for {cls.__name__}; known: {sorted(fields)}")
    kwargs = {}
    for name, field in fields.items():
        here = f"{path}.{name}" if path else name
        if name not in document:
            if field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING:
                raise ValueError(f"{here}: required field of {cls.__name__} is missing")
            continue
        kwargs[name] = _convert(document[name], hints[name], here, delegates)
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:  # __post_init__ names Class.field itself
        raise ValueError(f"{path}: {exc}" if path else str(exc)) from None


def _convert(value: object, tp: object, path: str, delegates: Delegates) -> object:
    if tp in delegates:
        return delegates[tp](value, path)
    if dataclasses.is_dataclass(tp):
        return from_mapping(tp, {} if value is None else value, path, delegates)
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        errors = []
        for option in options:
            try:
                return _convert(value, option, path, delegates)
            except ValueError as exc:
                errors.append(str(exc))
        if len(options) == 1:
            raise ValueError(errors[0])
        names = ", ".join(getattr(o, "__name__", str(o)) for o in options)
        raise ValueError(f"{path}: expected one of ({names}), got {value!r}")
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ValueError(f"{path}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{path}[{i}]", delegates) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ValueError(f"{path}: expected a list of {len(args)} items, got {value!r}")
        pairs = enumerate(zip(value, args, strict=True))
        return tuple(_convert(v, a, f"{path}[{i}]", delegates) for i, (v, a) in pairs)
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ValueError(f"{path}: expected a mapping, got {value!r}")
        return {str(k): _convert(v, args[1], f"{path}.{k}", delegates) for k, v in value.items()}
    return _scalar(value, tp, path)


def convert_value(value: object, tp: object, path: str) -> object:
    """``value`` as annotation ``tp`` (see the module docstring); ValueError naming ``path``."""
    return _convert(value, tp, path, {})


def _scalar(value: object, tp: object, path: str) -> object:
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
    elif tp is float:
        number = None
        if isinstance(value, int | float) and not isinstance(value, bool):
            number = float(value)
        elif isinstance(value, str):  # YAML 1.1 reads 1e-3 (no dot) as a string
            try:
                number = float(value)
            except ValueError:
                pass
        if number is not None:
            if math.isfinite(number):
                return number
            raise ValueError(f"{path}: expected a finite float, got {value!r}")
    elif tp is str:
        if isinstance(value, str):
            return value
    else:
        return value  # typing.Any and friends: taken as is
    name = getattr(tp, "__name__", str(tp))
    raise ValueError(f"{path}: expected {name}, got {value!r}")


def parse_key_values(items: list[str], flag: str = "--option") -> dict[str, float | bool | str]:
    """``KEY=VALUE`` strings (command-line ``flag``) -> a mapping; values typed as YAML
    scalars (1.5, true, joint), text that is no YAML scalar kept as text, then typed by
    the option it sets (``tasks.task_entry.options_into``)."""
    import yaml

    parsed = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"{flag} must look like KEY=VALUE, got {item!r}")
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError:  # not a YAML scalar ("[x"): the text itself, typed by the option
            pass
        # Option maps hold float | bool | str (as in YAML files); an int field gets its
        # integral float back in ``tasks.task_entry.options_into``.
        parsed[key.strip()] = float(value) if isinstance(value, int) and not isinstance(value, bool) else value
    return parsed
