# SPDX-License-Identifier: Apache-2.0
"""Output paths, checked before a command starts anything: a folder it can create or write in, a file
it can write.

Each check raises :class:`~coloco.errors.ConfigError` naming the path, the option and the cause
(the command line prints it as one line and exits with status 2). The checks try what the
command will do — create the first missing folder, or a file in the folder — and undo it at
once, so that read-only mounts, ``/proc`` and a file in the way are found whoever runs them
(permission bits alone say nothing for root). Nothing is left behind.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

from coloco.errors import ConfigError


def check_out_dir(path: str | Path, option: str = "--out") -> Path:
    """``path`` as a Path, once it is a folder this process can write in, or one it can create."""
    path = Path(path)
    _check_folder(path, path, option)
    return path


def check_out_file(path: str | Path, option: str = "--out", inputs: Iterable[str | Path] = ()) -> Path:
    """``path`` as a Path, once it is a file this process can write (replacing it if it exists), in a folder
    that exists or can be created, and none of ``inputs`` (files the command reads)."""
    path = Path(path)
    if os.path.isdir(path):
        raise ConfigError(str(path), option, "is a folder, not a file")
    for source in inputs:
        with contextlib.suppress(OSError):
            if os.path.exists(path) and os.path.samefile(path, source):
                raise ConfigError(str(path), option, "is the input file itself")
    if os.path.lexists(path):
        if not os.path.exists(path):
            raise ConfigError(str(path), option, "is a broken symbolic link")
        try:
            with open(path, "r+b"):  # opened for writing, not truncated
                pass
        except OSError as exc:
            raise ConfigError(str(path), option, f"cannot be written: {_why(exc)}") from None
        return path
    folder = path.parent
    if _check_folder(folder, path, option):
        try:
            with open(path, "xb"):
                pass
            os.unlink(path)
        except OSError as exc:
            raise ConfigError(str(path), option, f"cannot be created: {_why(exc)}") from None
    return path


def _check_folder(folder: Path, named: Path, option: str) -> bool:
    """Raise ConfigError (naming ``named``) unless ``folder`` is a writable folder or can be created;
    True if it exists."""
    missing: Path | None = None
    probe = folder
    while not os.path.lexists(probe) and probe != probe.parent:
        missing, probe = probe, probe.parent
    if os.path.lexists(probe) and not os.path.exists(probe):
        raise ConfigError(str(named), option, f"{probe} is a broken symbolic link")
    if not os.path.isdir(probe):
        what = "exists and is not a folder" if probe == named else f"needs the folder {probe}, which is a file"
        raise ConfigError(str(named), option, what)
    if missing is not None:  # create a folder where the first missing one would go, and remove it: the
        try:  # named folder itself never appears before the command makes it
            os.rmdir(tempfile.mkdtemp(prefix=".coloco-create-check-", dir=probe))
        except OSError as exc:
            raise ConfigError(str(named), option, f"cannot create the folder {missing}: {_why(exc)}") from None
        return False
    try:
        fd, probe_file = tempfile.mkstemp(prefix=".coloco-write-check-", dir=folder)
        os.close(fd)
        os.unlink(probe_file)
    except OSError as exc:
        raise ConfigError(str(named), option, f"cannot write in the folder {folder}: {_why(exc)}") from None
    return True


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__
