"""Input files read and output paths checked at the command boundary, errors naming the path.

A run that fails on its output path after minutes of simulation (or after a hand was
driven) loses the work; a folder created and then abandoned misleads the next reader. So
outputs are checked before any work starts, without creating anything: the nearest
existing ancestor must be a writable directory (probed with a temporary file, because
``os.access`` says yes to root on read-only mounts such as ``/proc``).
"""

from __future__ import annotations

import os
import pathlib
import stat
import tempfile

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


def check_output_dir(path: str | os.PathLike, what: str, marker: str | None = None) -> pathlib.Path:
    """``path`` can be used as an output folder (it exists as a writable folder or can be
    created); nothing is created. ``marker``: a file that makes an existing non-empty
    folder one of ours (``config.yaml`` of a run folder), which may be written over; any
    other non-empty folder is refused. ValueError naming ``what`` and the path otherwise."""
    if str(path) == "":
        raise ValueError(f"{what} must be a folder path, got ''")
    path = pathlib.Path(path)
    if path.is_symlink() and not path.exists():
        raise ValueError(f"{what} {path} is a link to {path.resolve()}, which does not exist")
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what} {path} exists and is not a folder")
    if marker is not None and path.is_dir() and any(path.iterdir()) and not (path / marker).exists():
        raise ValueError(
            f"{what} {path} is a folder that holds other things (no {marker}); "
            "give a new folder (an earlier run's folder is overwritten)"
        )
    _probe_writable(_nearest_existing(path), what, path)
    return path
