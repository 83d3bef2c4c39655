# SPDX-License-Identifier: Apache-2.0
"""Silence C libraries that print to the process's standard output (PyBullet prints its build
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
    """Redirect file descriptor 1 to /dev/null for the duration (Python-level output is flushed first)."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no usable stdout (e.g. closed): nothing to silence
        yield
        return
    try:
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        sys.stdout.flush()
        _flush_c_stdio()
        os.dup2(saved, 1)
        os.close(saved)
