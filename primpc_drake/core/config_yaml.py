"""Config dataclasses from YAML, by Drake's ``yaml_load_typed`` as it is.

Drake's loader builds the schema's defaults and assigns the document's fields one by
one; what it does not do is say *where* a document is wrong. :func:`load_config` first
walks the document against the schema -- unknown keys, missing required keys
(``config_checks.required``), values of the wrong type, an unknown ``!Tag`` -- naming
each by its dotted path (``controller.mpc.latency_s``), then loads it with Drake's
loader (checks deferred meanwhile) and runs every ``Config.check`` once on the loaded
tree. Needs ``pydrake.common.yaml`` only, so driver processes load their YAML with it.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import types
import typing
from collections.abc import Mapping

from primpc_drake.core import config_checks as checks
from primpc_drake.core.paths import read_text_file
from primpc_drake.core.yaml_text import check_yaml_text

_SCALARS = (bool, int, float, str)


def _field_types(cls: type) -> dict[str, object]:
    return {f.name: f.type for f in dataclasses.fields(cls) if f.init}


def _union_members(tp: object) -> dict[str, type]:
    """Class name -> class of the dataclasses in a Union annotation (empty otherwise)."""
    if typing.get_origin(tp) not in (typing.Union, types.UnionType):
        return {}
    return {a.__name__: a for a in typing.get_args(tp) if dataclasses.is_dataclass(a)}


# Fields that moved: the error says where they went.
_MOVED = {("PlannerSettings", "num_elites"): "controller.planner.optimizer: !CemConfig {num_elites: N}"}


def _scalar_ok(value: object, tp: object) -> bool:
    """What Drake's loader would take for ``tp`` (YAML 1.1 reads ``1e-3`` as text)."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return any(_scalar_ok(value, a) for a in typing.get_args(tp) if a is not type(None))
    if isinstance(value, bool):
        return tp is bool
    if tp is float:
        if isinstance(value, str):
            try:
                float(value)
            except ValueError:
                return False
            return True
        return isinstance(value, int | float)
    if tp is int:
        if isinstance(value, str):
            try:
                int(value)
            except ValueError:
                return False
            return True
        return isinstance(value, int) or (isinstance(value, float) and value.is_integer())
    if tp is str:
        return isinstance(value, str)
    return tp is not bool


def _check_value(value: object, tp: object, here: str) -> None:
    members = _union_members(tp)
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if value is None and type(None) in args:
        return
    if dataclasses.is_dataclass(tp):
        _check_document(value, tp, here)
    elif members:
        if not isinstance(value, Mapping):
            raise ValueError(
                f"{here}: expected a mapping, tagged with one of {['!' + m for m in members]}, got {value!r}"
            )
        tag = str(value.get("_tag", "!" + next(iter(members))))[1:]
        if tag not in members:
            raise ValueError(f"{here}: unknown tag !{tag}; one of {['!' + m for m in members]}")
        _check_document(value, members[tag], here, union_member=True)
    elif origin is list:
        if not isinstance(value, list):
            raise ValueError(f"{here}: expected a list, got {value!r}")
        for i, item in enumerate(value):
            _check_value(item, args[0], f"{here}[{i}]")
    elif origin is dict:
        if not isinstance(value, Mapping):
            raise ValueError(f"{here}: expected a mapping, got {value!r}")
        for key, item in value.items():
            if not isinstance(item, _SCALARS) or not _scalar_ok(item, args[1]):
                raise ValueError(f"{here}.{key}: expected a number, bool or string, got {item!r}")
    elif not isinstance(value, _SCALARS) or not _scalar_ok(value, tp):
        name = getattr(tp, "__name__", None) or " or ".join(a.__name__ for a in args if a is not type(None))
        raise ValueError(f"{here}: expected {name}, got {value!r}")


def _check_document(document: object, cls: type, path: str = "", union_member: bool = False) -> None:
    """Unknown keys, missing required keys and wrongly typed values, each named by its
    dotted path -- Drake's loader would refuse them too, without the path."""
    where = path or "the top level"
    if not isinstance(document, Mapping):
        raise ValueError(f"{where}: expected a mapping of {cls.__name__} fields, got {document!r}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    if "_tag" in document and not union_member:
        raise ValueError(
            f"{where}: a tag ({document['_tag']}) belongs only on a choice of types "
            f"(controller.planner.optimizer), not on a {cls.__name__}"
        )
    unknown = sorted(set(document) - set(fields) - {"_tag"})
    if unknown:
        moved = [f"{name} is now {_MOVED[cls.__name__, name]}" for name in unknown if (cls.__name__, name) in _MOVED]
        raise ValueError(
            f"{where}: unknown field(s) {unknown} for {cls.__name__}; known: {sorted(fields)}"
            + (f" ({'; '.join(moved)})" if moved else "")
        )
    for name, field in fields.items():
        here = f"{path}.{name}" if path else name
        if name in document:
            _check_value(document[name], field.type, here)
        elif field.metadata.get("required"):
            raise ValueError(f"{here}: required field of {cls.__name__} is missing")


def load_config(
    schema: type,
    data: str | None = None,
    filename: str | os.PathLike | None = None,
    defaults: object = None,
    source: str | None = None,
) -> object:
    """``schema`` (a config dataclass) from YAML text or a file, by Drake's
    ``yaml_load_typed``; keys left out keep ``defaults`` (else the schema's own). The
    document is checked first (dotted paths), the loaded tree once after (``check_all``)."""
    from pydrake.common.yaml import yaml_load, yaml_load_typed

    if (data is None) == (filename is None):
        raise ValueError("give exactly one of data= and filename=")
    source = source or ("config" if filename is None else str(filename))
    if filename is not None:
        data = read_text_file(filename, "config file")  # missing, a folder, binary: say so
    check_yaml_text(data, source)
    try:
        document = yaml_load(data=data)
    except Exception as exc:  # noqa: BLE001 -- yaml syntax errors of any kind
        raise ValueError(f"{source}: not valid YAML: {exc}") from None
    try:
        _check_document({} if document is None else document, schema)
        with checks.deferred():
            start = copy.deepcopy(defaults) if defaults is not None else schema()
            loaded = yaml_load_typed(schema=schema, data=data, defaults=start) if document else start
        checks.check_all(loaded)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ValueError(f"{source}: {exc}") from None
    return loaded
