# SPDX-License-Identifier: Apache-2.0
"""Stopping a long coloco command the way a user does: start it, wait for its first progress line,
send SIGTERM, collect what it printed. The process is killed and reaped if it does not stop."""

from __future__ import annotations

import signal
import subprocess
from dataclasses import dataclass

import procfs


@dataclass
class Stopped:
    returncode: int
    stdout: str
    stderr: str
    children: list[int]  # the command's child processes when it was signalled


def sigterm_after_first_result(command: list[str], timeout_s: float = 120.0) -> Stopped:
    """Run ``command``; at its first line on stderr starting ``[1/`` (one run or trial finished)
    send SIGTERM and wait up to ``timeout_s`` for it to exit."""
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        seen = []
        for line in proc.stderr:
            seen.append(line)
            if line.startswith("[1/"):
                break
        children = procfs.children(proc.pid)
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return Stopped(proc.returncode, stdout, "".join(seen) + stderr, children)
