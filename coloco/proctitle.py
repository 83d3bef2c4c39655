# SPDX-License-Identifier: Apache-2.0
"""Process titles that name a run's processes in ``ps`` and ``top``.

A spawned child's command line is otherwise ``python -c "from multiprocessing.spawn import
spawn_main; …"``, the same for every role. :func:`set_title` rewrites it to ``coloco agent/2
run=<run_id>`` (what ``ps -o pid,args``, ``pgrep -f`` and ``/proc/<pid>/cmdline`` show) with the
``setproctitle`` package, and sets the kernel's 15-byte process name (``/proc/<pid>/comm``: what
``top``, ``ps -o comm`` and ``pgrep`` without ``-f`` show) to the role name alone, e.g. ``agent/2``
(``coloco supervisor`` would be cut to ``coloco supervis``).
"""

from __future__ import annotations

import contextlib
import sys

#: Bytes the kernel keeps of a process name (TASK_COMM_LEN − 1).
COMM_LEN = 15


def title(role: str, run_id: str) -> str:
    """The command line a process of ``role`` in run ``run_id`` shows: ``coloco <role> run=<run_id>``."""
    return f"coloco {role} run={run_id}"


def set_title(role: str, run_id: str) -> None:
    """Show ``coloco <role> run=<run_id>`` as this process's command line and ``role`` (cut to 15 bytes)
    as its name. Best effort: where neither is possible (not Linux, no ``setproctitle``) nothing changes."""
    try:
        import setproctitle
    except ImportError:  # a dependency, but a title is not worth failing a run for
        pass
    else:
        setproctitle.setproctitle(title(role, run_id))  # on Linux it also sets comm (to the title's start)
    set_comm(role)


def set_comm(name: str) -> None:
    """Set this process's kernel name (the main thread's ``comm``) to ``name``'s first 15 bytes."""
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(OSError), open("/proc/self/comm", "wb") as f:
        f.write(name.encode()[:COMM_LEN])
