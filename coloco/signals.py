# SPDX-License-Identifier: Apache-2.0
"""Holding a Ctrl-C back through a stretch of work that must not be cut in the middle.

A KeyboardInterrupt raised inside an import or a process spawn leaves things half done (a child
started but not yet tracked; once, while the command line imported its sub-commands, the launcher
then exited by SIGINT instead of with its status 130). Inside :func:`held_sigint` a Ctrl-C only sets
a flag; the caller looks at it when the stretch is over and stops as it sees fit.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType


@contextlib.contextmanager
def held_sigint() -> Iterator[list[bool]]:
    """Inside: a SIGINT sets ``held[0] = True`` (the yielded list) instead of raising KeyboardInterrupt.

    Only in the main thread (the only one Python delivers signals to), and only if SIGINT is not
    ignored (a Ctrl-C this process ignores stays ignored); elsewhere it changes nothing."""
    held = [False]
    previous = signal.getsignal(signal.SIGINT) if threading.current_thread() is threading.main_thread() else None
    if previous in (None, signal.SIG_IGN):
        yield held
        return

    def hold(signum: int, frame: FrameType | None) -> None:
        held[0] = True

    signal.signal(signal.SIGINT, hold)
    try:
        yield held
    finally:
        signal.signal(signal.SIGINT, previous)  # runs a SIGINT still pending through ``hold`` first
