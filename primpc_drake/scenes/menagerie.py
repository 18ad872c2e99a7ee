"""Locating MuJoCo Menagerie models (Allegro hand, Franka Panda) without copying them.

Models come through the ``mujoco-menagerie`` package: with internet it downloads and
caches them; offline, ``MENAGERIE_ROOT`` names a folder that holds the model folders
(``wonik_allegro/``, ``franka_emika_panda/``). No model file is ever committed here.
"""

from __future__ import annotations

import os
import pathlib

import mujoco

ALLEGRO = ("wonik_allegro", "right_hand")
PANDA = ("franka_emika_panda", "panda_nohand")


class MenagerieModelNotFound(RuntimeError):
    """A menagerie model could neither be found under MENAGERIE_ROOT nor downloaded."""


def model_xml(robot: str, entry: str) -> pathlib.Path:
    """Path of a menagerie entry point's XML, downloading the robot on first use."""
    import mujoco_menagerie  # deferred: a clear error below beats an ImportError trace

    root = os.environ.get("MENAGERIE_ROOT")
    try:
        path = mujoco_menagerie.get(robot).xml(entry)
    except Exception as exc:  # noqa: BLE001 - any failure means "model unavailable"
        where = (
            f"MENAGERIE_ROOT={root!r} has no usable '{robot}/{entry}.xml'"
            if root
            else "MENAGERIE_ROOT is not set and downloading it failed"
        )
        raise MenagerieModelNotFound(
            f"Menagerie model '{robot}/{entry}' not found: {where} ({exc}). "
            "Set MENAGERIE_ROOT to a folder holding the menagerie model folders "
            "(e.g. MENAGERIE_ROOT=../shared/menagerie), or allow the download."
        ) from exc
    if not path.is_file():
        raise MenagerieModelNotFound(
            f"Menagerie model '{robot}/{entry}' not found: {path} does not exist. "
            "Set MENAGERIE_ROOT to a folder holding the menagerie model folders."
        )
    return path


def load_spec(robot: str, entry: str) -> mujoco.MjSpec:
    """An editable MjSpec of a menagerie entry point (fresh on every call)."""
    return mujoco.MjSpec.from_file(str(model_xml(robot, entry)))
