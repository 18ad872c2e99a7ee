"""Input files read and output paths checked at the command boundary, errors naming the path.

A run that fails on its output path after minutes of simulation (or after a hand was
driven) loses the work; a folder created and then abandoned misleads the next reader. So
outputs are checked before any work starts, without creating anything: the nearest
existing ancestor must be a writable directory (probed with a temporary file, because
``os.access`` says yes to root on read-only mounts such as ``/proc``). An existing output
folder must be one of ours (``core.folders``' marker): a folder of the user's files is
refused, never written over, and a folder being written by another command is locked.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import re
import shutil
import stat
import tempfile
from collections.abc import Callable, Collection

from primpc_drake.core.folders import KIND_TEXT, LOCK_FILE, MARKER_FILE, folder_lock, read_marker, write_marker

MAX_TEXT_BYTES = 10_000_000  # a config or campaign file is a few kB; /dev/zero is not one


def read_text_file(path: str | os.PathLike, what: str) -> str:
    """The UTF-8 text of ``path``; ValueError ``"<what> <path> ..."`` when it is missing,
    a directory, unreadable or not UTF-8 text."""
    path = pathlib.Path(path)
    if not path.exists():
        raise ValueError(f"{what} {path} does not exist")
    if path.is_dir():
        raise ValueError(f"{what} {path} is a directory, expected a file")
    if not path.is_file():
        raise ValueError(f"{what} {path} is not a regular file")
    if path.stat().st_size > MAX_TEXT_BYTES:
        raise ValueError(f"{what} {path} is {path.stat().st_size} bytes, more than a text config can be")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{what} {path} cannot be read: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{what} {path} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
            f"{exc.start}); is it a binary file?"
        ) from None


def _nearest_existing(path: pathlib.Path) -> pathlib.Path:
    path = path.absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _probe_writable(directory: pathlib.Path, what: str, target: pathlib.Path) -> None:
    if not directory.is_dir():
        raise ValueError(f"{what} {target}: {directory} is not a directory")
    try:
        fd, probe = tempfile.mkstemp(prefix=".primpc-write-probe-", dir=directory)
    except OSError as exc:
        raise ValueError(
            f"{what} {target} cannot be written: no file can be created in {directory} ({exc.strerror or exc})"
        ) from None
    os.close(fd)
    os.unlink(probe)


def check_output_file(path: str | os.PathLike, what: str) -> pathlib.Path:
    """``path`` can be written as a file (missing parents may be created); nothing is
    created. ValueError naming ``what`` and the path otherwise."""
    if str(path) in ("", "."):
        raise ValueError(f"{what} must be a file path, got {str(path)!r}")
    path = pathlib.Path(path)
    if path.is_symlink():
        target = path.resolve()
        if not target.parent.is_dir():
            raise ValueError(f"{what} {path} is a link to {target}, whose folder does not exist")
    if path.is_dir():
        raise ValueError(f"{what} {path} is a directory, expected a file path")
    if path.exists() and not stat.S_ISREG(path.stat().st_mode):
        raise ValueError(f"{what} {path} is not a regular file (a device or a pipe?)")
    if path.exists():
        if not os.access(path, os.W_OK):
            raise ValueError(f"{what} {path} exists and is not writable")
        _probe_writable(path.parent if str(path.parent) else pathlib.Path("."), what, path)
        return path
    _probe_writable(_nearest_existing(path.parent), what, path)
    return path


def _listing(names: list[str], limit: int = 4) -> str:
    shown = ", ".join(sorted(names)[:limit])
    return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")


def check_folder_ours(
    path: pathlib.Path,
    what: str,
    kind: str,
    *,
    entries: Collection[str] | None = None,
    legacy: Callable[[pathlib.Path], bool] | None = None,
    campaign: str | None = None,
) -> None:
    """An existing folder ``path`` may be written as a folder of ``kind`` (``core.folders``):
    empty, or marked as ours of that kind (and of ``campaign``, when given) holding only
    ``entries`` (None: anything), or unmarked but one of ours from before markers
    (``legacy(path)``). ValueError naming ``what`` and the folder otherwise: a folder of
    the user's files, or of another kind, is never written into."""
    present = [e.name for e in path.iterdir() if e.name not in (MARKER_FILE, LOCK_FILE)]
    marker = read_marker(path)
    if marker is None:
        if not present or (legacy is not None and legacy(path)):
            return
        raise ValueError(
            f"{what} {path} holds other things than a folder primpc made ({_listing(present)}); "
            "give a new or empty folder (nothing in this one is written over)"
        )
    if marker["kind"] != kind:
        raise ValueError(f"{what} {path} is {KIND_TEXT[marker['kind']]}, not {KIND_TEXT[kind]}; give another folder")
    if campaign is not None and marker.get("campaign") != campaign:
        raise ValueError(
            f"{what} {path} is the folder of campaign {marker.get('campaign')!r}, not of {campaign!r}; "
            "give another folder"
        )
    # ``<entry>.tmp<pid>``: an atomic write that a killed process did not finish
    others = [] if entries is None else [n for n in present if re.sub(r"\.tmp[0-9]+$", "", n) not in entries]
    if others:
        raise ValueError(
            f"{what} {path} is {KIND_TEXT[kind]} that also holds {_listing(others)}, which primpc did not "
            "write; move them out or give another folder"
        )


def check_output_dir(
    path: str | os.PathLike,
    what: str,
    kind: str | None = None,
    *,
    entries: Collection[str] | None = None,
    legacy: Callable[[pathlib.Path], bool] | None = None,
    campaign: str | None = None,
) -> pathlib.Path:
    """``path`` can be used as an output folder (it exists as a writable folder or can be
    created); nothing is created. With ``kind``, an existing folder must also be ours of
    that kind (:func:`check_folder_ours`; an earlier run of ours may be written over).
    ValueError naming ``what`` and the path otherwise."""
    if str(path) == "":
        raise ValueError(f"{what} must be a folder path, got ''")
    path = pathlib.Path(path)
    if path.is_symlink() and not path.exists():
        raise ValueError(f"{what} {path} is a link to {path.resolve()}, which does not exist")
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what} {path} exists and is not a folder")
    if kind is not None and path.is_dir():
        check_folder_ours(path, what, kind, entries=entries, legacy=legacy, campaign=campaign)
    _probe_writable(_nearest_existing(path), what, path)
    return path


class OwnedFolder:
    """An output folder this process created or took over, marked and locked
    (:func:`own_output_dir`); :meth:`release` (or the end of the process) unlocks it."""

    def __init__(self, path: pathlib.Path, lock: contextlib.AbstractContextManager):
        self.path, self._lock = path, lock

    def release(self) -> None:
        lock, self._lock = self._lock, None
        if lock is not None:
            lock.__exit__(None, None, None)

    def __enter__(self) -> OwnedFolder:
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def __del__(self) -> None:
        self.release()


def own_output_dir(
    path: str | os.PathLike,
    what: str,
    kind: str,
    *,
    entries: Collection[str] | None = None,
    legacy: Callable[[pathlib.Path], bool] | None = None,
    clear: Collection[str] = (),
    **marker_fields: object,
) -> OwnedFolder:
    """Create ``path`` (if needed), lock it (``core.folders.folder_lock``: a second command
    on it fails at once), check under the lock that it is ours (:func:`check_folder_ours`),
    remove the ``clear`` entries an earlier run of ours left (so two runs never mix) and
    mark it. ``marker_fields`` (e.g. ``campaign``) are stored in a new marker and, where a
    marker exists, must match it."""
    path = check_output_dir(path, what, kind, entries=entries, legacy=legacy, campaign=marker_fields.get("campaign"))
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{what} {path} cannot be created ({exc.strerror or exc})") from None
    lock = folder_lock(path, what)
    lock.__enter__()
    owned = OwnedFolder(path, lock)
    try:
        check_folder_ours(path, what, kind, entries=entries, legacy=legacy, campaign=marker_fields.get("campaign"))
        for name in clear:
            entry = path / name
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry)
            elif entry.exists() or entry.is_symlink():
                entry.unlink()
        if read_marker(path) is None:
            write_marker(path, kind, **marker_fields)
    except BaseException:
        owned.release()
        raise
    return owned
