# SPDX-License-Identifier: Apache-2.0
"""Read-only Linux /proc probes for the reliability tests and benchmarks: process state, children,
resident memory, and the sockets and multicast groups a set of processes holds."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

#: IPv4 and IPv6 loopback addresses as /proc/net/tcp* prints them (IPv4 in host byte order).
LOOPBACK_HEX = frozenset({"0100007F", "00000000000000000000000001000000", "0000000000000000FFFF00000100007F"})
#: The unspecified address (remote end of a listening socket).
ANY_HEX = frozenset({"00000000", "00000000000000000000000000000000"})
_TCP_LISTEN = "0A"


def _stat_fields(pid: int) -> list[str] | None:
    """Fields of /proc/<pid>/stat after the command name (state first), or None if gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def state(pid: int) -> str | None:
    """One-letter process state (R, S, T = stopped, Z = zombie, …), or None if the PID is gone."""
    fields = _stat_fields(pid)
    return fields[0] if fields else None


def alive(pid: int) -> bool:
    """True if ``pid`` exists and is not a zombie."""
    s = state(pid)
    return s is not None and s != "Z"


def parent(pid: int) -> int | None:
    fields = _stat_fields(pid)
    return int(fields[1]) if fields else None


def group(pgid: int) -> list[int]:
    """PIDs of process group ``pgid`` that are alive (not zombies), sorted."""
    out = []
    for entry in os.listdir("/proc"):
        fields = _stat_fields(int(entry)) if entry.isdigit() else None
        if fields and fields[0] != "Z" and int(fields[2]) == pgid:
            out.append(int(entry))
    return sorted(out)


def children(ppid: int) -> list[int]:
    """PIDs whose parent is ``ppid`` (zombies included), sorted."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit() and parent(int(entry)) == ppid:
            out.append(int(entry))
    return sorted(out)


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def spawned_child(pid: int) -> bool:
    """True if ``pid`` is a role or recorder process a launcher spawned: ``spawn_main(...)`` while it starts,
    then titled ``coloco <role> run=<run_id>`` (coloco/proctitle.py)."""
    line = cmdline(pid)
    return "spawn_main" in line or (line.startswith("coloco ") and " run=" in line)


def titled(run_id: str) -> dict[str, int]:
    """Role name → PID of every live process whose command line is ``coloco <role> run=<run_id>``, found by
    scanning /proc as a user with ``ps -o pid,args`` would."""
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        words = cmdline(int(entry)).split()
        if len(words) == 3 and words[0] == "coloco" and words[2] == f"run={run_id}" and alive(int(entry)):
            out[words[1]] = int(entry)
    return out


def comm(pid: int) -> str:
    """The kernel's name of ``pid`` (what ``top`` shows), or "" if it is gone."""
    try:
        return Path(f"/proc/{pid}/comm").read_text().rstrip("\n")
    except OSError:
        return ""


def maps(pid: int, fragment: str) -> bool:
    """True if a file whose path contains ``fragment`` is mapped into ``pid`` (e.g. an extension module
    it imported); False if not, or if the process is gone."""
    try:
        with open(f"/proc/{pid}/maps") as f:
            return any(fragment in line for line in f)
    except OSError:
        return False


def sigint_shielded(pid: int) -> bool | None:
    """True if SIGINT is blocked (in the main thread) or ignored by ``pid``: a Ctrl-C would not reach its
    Python code; None if the process is gone."""
    try:
        fields = dict(line.split(":\t", 1) for line in Path(f"/proc/{pid}/status").read_text().splitlines()
                      if ":\t" in line)  # fmt: skip
        mask = int(fields["SigBlk"], 16) | int(fields["SigIgn"], 16)
    except (OSError, KeyError, ValueError):
        return None
    return bool(mask & (1 << (2 - 1)))  # SIGINT is signal 2: bit 1


def rss_kib(pid: int) -> int | None:
    """Resident set size (VmRSS), KiB; None if the process is gone (or a zombie)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def wait_gone(pids: Iterable[int], timeout: float) -> list[int]:
    """PIDs still alive (not gone, not zombies) after up to ``timeout`` s."""
    pids = list(pids)
    deadline = time.monotonic() + timeout
    while True:
        left = [p for p in pids if alive(p)]
        if not left or time.monotonic() >= deadline:
            return left
        time.sleep(0.05)


def still_our_children(pids: Iterable[int]) -> list[int]:
    """The subset of ``pids`` that are still children of this process (alive or unreaped): should be empty."""
    me = os.getpid()
    return [p for p in pids if parent(p) == me]


@dataclass(frozen=True)
class InetSocket:
    """One TCP/UDP socket: its table (tcp, tcp6, udp, udp6), addresses (hex, as /proc prints them), ports, TCP state."""

    table: str
    local: str
    remote: str
    tcp_state: str
    local_port: int = 0
    remote_port: int = 0

    @property
    def listening(self) -> bool:
        return self.table.startswith("tcp") and self.tcp_state == _TCP_LISTEN


def inet_sockets() -> dict[str, InetSocket]:
    """Inode → socket for every TCP and UDP socket of the machine's network namespace."""
    out = {}
    for table in ("tcp", "tcp6", "udp", "udp6"):
        path = Path(f"/proc/net/{table}")
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            cols = line.split()
            (local, lport), (remote, rport) = cols[1].split(":"), cols[2].split(":")
            out[cols[9]] = InetSocket(table, local, remote, cols[3], int(lport, 16), int(rport, 16))
    return out


def socket_inodes(pid: int) -> set[str]:
    """Inodes of the sockets process ``pid`` holds open (empty if it is gone)."""
    inodes = set()
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return inodes
    for fd in fds:
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    return inodes


def sockets_of(pids: Iterable[int]) -> list[tuple[int, InetSocket]]:
    """Every TCP/UDP socket the processes hold, as (pid, socket)."""
    table = inet_sockets()
    return [(pid, table[i]) for pid in pids for i in sorted(socket_inodes(pid)) if i in table]


def exposure(pids: Iterable[int]) -> list[str]:
    """What would break "closed by default": UDP sockets, and TCP sockets bound or connected off loopback."""
    problems = []
    for pid, s in sockets_of(pids):
        if not s.table.startswith("tcp"):
            problems.append(f"pid {pid} holds a {s.table} socket")
        elif s.local not in LOOPBACK_HEX:
            problems.append(f"pid {pid} {'listens' if s.listening else 'is bound'} on {s.local}")
        elif s.remote not in LOOPBACK_HEX | ANY_HEX:
            problems.append(f"pid {pid} is connected to {s.remote}")
    return problems


def multicast_groups() -> set[str]:
    """Lines of /proc/net/igmp and igmp6: the multicast groups joined on this machine."""
    groups = set()
    for name in ("igmp", "igmp6"):
        path = Path(f"/proc/net/{name}")
        if path.exists():
            groups.update(line.strip() for line in path.read_text().splitlines())
    return groups


class RssSampler:
    """Samples the resident memory of a changing set of processes every ``period_s`` s in a thread.

    ``samples[pid]`` is a list of (time.monotonic(), KiB); ``ticks`` the caller's progress marks
    (e.g. the run's tick) at each sampling round, from ``progress()``.
    """

    def __init__(self, pids: Callable[[], Iterable[int]], period_s: float = 0.25,
                 progress: Callable[[], int] | None = None):  # fmt: skip
        self._pids = pids
        self._period = period_s
        self._progress = progress or (lambda: 0)
        self.samples: dict[int, list[tuple[float, int]]] = {}
        self.rounds: list[tuple[float, int]] = []  # (time, progress) of each round
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._main, daemon=True, name="rss-sampler")

    def _main(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            self.rounds.append((now, self._progress()))
            for pid in self._pids():
                kib = rss_kib(pid)
                if kib is not None:
                    self.samples.setdefault(pid, []).append((now, kib))
            self._stop.wait(self._period)

    def start(self) -> RssSampler:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(10.0)
