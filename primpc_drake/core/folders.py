"""Output folders that are ours: a marker file says who made them, a lock says who writes now.

A run, trial or campaign folder gets ``.primpc-folder`` (JSON: format, kind, created_utc and,
for campaigns and their trials, the campaign's name) when primpc creates it, so a later
command can tell its own folder from a user's folder of notes that happens to hold a
``config.yaml`` (which is never written over). While a command writes a folder it holds an
exclusive ``fcntl.flock`` on ``.primpc.lock`` inside it: a second command on the same folder
fails at once instead of mixing its files with the first one's. The kernel drops the lock
when its process ends, however it ends, so a killed run never leaves a folder locked.
"""

from __future__ import annotations

import contextlib
import datetime
import fcntl
import json
import os
import pathlib

MARKER_FILE = ".primpc-folder"
LOCK_FILE = ".primpc.lock"
MARKER_FORMAT = "primpc-folder/1"
KINDS = ("run", "trial", "campaign", "hardware")
KIND_TEXT = {
    "run": "a run folder",
    "trial": "a campaign's trial folder",
    "campaign": "a campaign folder",
    "hardware": "a hardware run's log folder",
}


def read_marker(folder: str | os.PathLike) -> dict | None:
    """The marker of ``folder`` (None when it has none); ValueError naming the file when it
    is damaged, so a folder of unknown origin is never taken for one of ours."""
    path = pathlib.Path(folder) / MARKER_FILE
    if not path.exists() and not path.is_symlink():
        return None
    try:
        marker = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"folder marker {path} cannot be read ({exc}); remove it if the folder is yours") from None
    if not (isinstance(marker, dict) and marker.get("format") == MARKER_FORMAT and marker.get("kind") in KINDS):
        raise ValueError(
            f"folder marker {path} is not a {MARKER_FORMAT} marker of kind {'|'.join(KINDS)}; "
            "remove it if the folder is yours"
        )
    return marker


def write_marker(folder: str | os.PathLike, kind: str, **fields: object) -> dict:
    """Mark ``folder`` (which exists) as ours, of ``kind``; ``fields`` are stored alongside."""
    if kind not in KINDS:
        raise ValueError(f"folder kind must be one of {KINDS}, got {kind!r}")
    folder = pathlib.Path(folder)
    marker = {
        "format": MARKER_FORMAT,
        "kind": kind,
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        **fields,
    }
    tmp = folder / f"{MARKER_FILE}.tmp{os.getpid()}"
    tmp.write_text(json.dumps(marker, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, folder / MARKER_FILE)
    return marker


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike, what: str):
    """Hold ``folder``'s write lock (the folder exists) for the ``with`` block; RuntimeError
    at once, naming ``what`` and the folder, if another process (or another open of the
    lock in this one) holds it. The lock file holds the owner's pid, for the message."""
    folder = pathlib.Path(folder)
    path = folder / LOCK_FILE
    while True:
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                owner = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            finally:
                os.close(fd)
            raise RuntimeError(
                f"{what} {folder} is in use by process {owner} (another primpc command writes there); "
                "wait for it to end or give another folder"
            ) from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the holder before us removed the file as we opened it: take the new one
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield path
    finally:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()  # before the unlock: a waiter that opened it retries on the new file
        os.close(fd)
