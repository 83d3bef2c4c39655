# SPDX-License-Identifier: Apache-2.0
"""Silence C libraries that print to the process's standard streams (PyBullet prints its build
time on import and ``argv[0]=`` on connect), so that coloco's own output stays readable."""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator

try:
    _LIBC: ctypes.CDLL | None = ctypes.CDLL(None)
except OSError:  # pragma: no cover - no C library to flush
    _LIBC = None


def _flush_c_stdio() -> None:
    """Flush the C library's stdout buffer, or its text would reach the real stdout later."""
    if _LIBC is not None:
        _LIBC.fflush(None)


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Redirect file descriptors 1 and 2 to /dev/null for the duration (Python's own buffers are
    flushed first; Python exceptions still propagate and are reported after the block)."""
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no usable standard streams: nothing to silence
        yield
        return
    try:
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), 1)
            os.dup2(devnull.fileno(), 2)
            yield
    finally:
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        _flush_c_stdio()
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
