"""Primitive files: one ``.npz`` holding the arrays and a JSON metadata string.

Format version 1 (``FORMAT_VERSION``): arrays ``q_bar`` (n,), ``basis`` (n, d),
``coef_min`` (d,), ``coef_max`` (d,), ``explained_variance`` (d,); ``joint_names`` and
all provenance (source, how it was made, gamma, date, ...) live in ``metadata_json``.
Optional: a gait cycle (``GaitCycle``) as ``cycle_q`` (M, n), ``cycle_period_rad`` () and
``cycle_rate_rad_s`` () (absent: 0).
Loading re-validates everything through ``Primitive`` (shapes, finiteness,
orthonormality) and names the file in every error.
"""

from __future__ import annotations

import json
import pathlib
import zipfile

import numpy as np

from primpc_drake.primitives.gait_cycle import GaitCycle
from primpc_drake.primitives.primitive import Primitive

FORMAT_VERSION = 1
_ARRAYS = ("q_bar", "basis", "coef_min", "coef_max", "explained_variance")


def save_primitive(primitive: Primitive, path: str | pathlib.Path) -> pathlib.Path:
    """Write ``primitive`` to ``path`` (``.npz`` appended if missing)."""
    path = pathlib.Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(path.suffix + ".npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        "format": "primpc-primitive",
        "format_version": FORMAT_VERSION,
        "joint_names": list(primitive.joint_names),
        **dict(primitive.metadata),
    }
    arrays = {name: getattr(primitive, name) for name in _ARRAYS}
    if primitive.cycle is not None:
        arrays.update(
            cycle_q=primitive.cycle.q,
            cycle_period_rad=np.array(primitive.cycle.period_rad),
            cycle_rate_rad_s=np.array(primitive.cycle.rate_rad_s),
        )
    np.savez(path, metadata_json=np.array(json.dumps(meta, sort_keys=True)), **arrays)
    return path


def load_primitive(path: str | pathlib.Path) -> Primitive:
    """Read and validate a primitive file; ValueError naming the file on any problem."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(
            f"primitive file {path} does not exist" if not path.exists() else f"primitive file {path} is not a file"
        )
    if not zipfile.is_zipfile(path):  # numpy would blame "pickled data" for any foreign bytes
        raise ValueError(f"primitive file {path} is not a .npz archive (see primpc primitives extract)")
    try:
        with np.load(path, allow_pickle=False) as npz:
            contents = {key: npz[key] for key in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ValueError(f"primitive file {path} is not a readable .npz: {exc}") from None
    missing = [k for k in (*_ARRAYS, "metadata_json") if k not in contents]
    if missing:
        raise ValueError(f"primitive file {path} lacks {missing}")
    try:
        meta = json.loads(str(contents["metadata_json"]))
    except json.JSONDecodeError as exc:
        raise ValueError(f"primitive file {path}: metadata_json is not JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"primitive file {path}: metadata_json must be a JSON object, got {type(meta).__name__}")
    for name in (*_ARRAYS, "cycle_q", "cycle_period_rad", "cycle_rate_rad_s"):
        array = contents.get(name)
        if array is not None and (not np.issubdtype(array.dtype, np.number) or np.iscomplexobj(array)):
            raise ValueError(f"primitive file {path}: {name} must hold real numbers, got dtype {array.dtype}")
    if np.any(np.abs(contents["q_bar"].astype(float)) > 10.0):
        raise ValueError(f"primitive file {path}: q_bar holds joint angles beyond +-10 rad")
    if meta.get("format") != "primpc-primitive" or meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(
            f"primitive file {path}: format {meta.get('format')!r} version "
            f"{meta.get('format_version')!r}, expected primpc-primitive version {FORMAT_VERSION}"
        )
    names = meta.pop("joint_names", None)
    for key in ("format", "format_version"):
        meta.pop(key)
    if ("cycle_q" in contents) != ("cycle_period_rad" in contents):
        raise ValueError(f"primitive file {path}: cycle_q and cycle_period_rad come together or not at all")
    try:
        cycle = None
        if "cycle_q" in contents:
            cycle = GaitCycle(
                contents["cycle_q"], float(contents["cycle_period_rad"]), float(contents.get("cycle_rate_rad_s", 0.0))
            )
        return Primitive(
            joint_names=tuple(names or ()), metadata=meta, cycle=cycle, **{name: contents[name] for name in _ARRAYS}
        )
    except ValueError as exc:
        raise ValueError(f"primitive file {path}: {exc}") from None
