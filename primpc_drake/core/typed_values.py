"""A task option's value (from YAML or ``--option KEY=VALUE``) checked against the
annotation of the option it sets, errors naming the option and the value, so a wrong
type fails at the boundary instead of deep inside a cost. (Config files do not come
through here: Drake's ``yaml_load_typed`` loads them, see ``config.simulation``.)

Supported annotations: ``bool``, ``int``, ``float`` (finite only), ``str``,
``X | None``, ``tuple[X, ...]`` / ``tuple[X, Y, Z]`` (from lists) and
``dict[str, scalar]``.
"""

from __future__ import annotations

import math
import types
import typing
from collections.abc import Mapping


def _convert(value: object, tp: object, path: str) -> object:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        errors = []
        for option in options:
            try:
                return _convert(value, option, path)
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
            return tuple(_convert(v, args[0], f"{path}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ValueError(f"{path}: expected a list of {len(args)} items, got {value!r}")
        pairs = enumerate(zip(value, args, strict=True))
        return tuple(_convert(v, a, f"{path}[{i}]") for i, (v, a) in pairs)
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ValueError(f"{path}: expected a mapping, got {value!r}")
        return {str(k): _convert(v, args[1], f"{path}.{k}") for k, v in value.items()}
    return _scalar(value, tp, path)


def convert_value(value: object, tp: object, path: str) -> object:
    """``value`` as annotation ``tp`` (see the module docstring); ValueError naming ``path``."""
    return _convert(value, tp, path)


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
