# SPDX-License-Identifier: Apache-2.0
"""Where a sweep's runs execute: a small interface and its implementations.

An executor takes a :class:`~coloco.deploy.sweeps.sweep_spec.RunSpec` and returns a
:class:`concurrent.futures.Future` of the worker's result (:func:`~coloco.deploy.sweeps.sweep_run.execute_run`,
which never raises). A future that raises means the *worker* failed (the process died, the
cluster lost the task); the sweep then calls :meth:`Executor.recover` and re-runs the runs that
were in flight one at a time, so the run that kills its worker is found and recorded as a crash.

- :class:`LocalPoolExecutor` (default): a process pool on this machine, spawn start method.
- :class:`InlineExecutor`: every run in the calling process, one after the other (debugging).
- :class:`DaskExecutor`: a Dask cluster (``dask[distributed]``, the ``cluster`` extra), a local
  one on loopback by default; tested here.
- Dask is imported lazily: :class:`ExecutorUnavailableError` when it is missing.
  Other engines (Ray, Slurm, Kubernetes) fit the same three methods; none is shipped untested.
  On a cluster, the run folders must be on storage the workers and the sweep share.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import logging
import multiprocessing
import os
from collections.abc import Callable
from typing import Any, Protocol

from coloco.deploy.sweeps.sweep_run import execute_run
from coloco.deploy.sweeps.sweep_spec import RunSpec

Worker = Callable[[RunSpec], dict[str, Any]]

#: Names accepted by ``coloco sweep --executor``.
EXECUTORS = ("local", "inline", "dask")


class ExecutorUnavailableError(RuntimeError):
    """The requested executor cannot be used here (e.g. its package is not installed)."""


class Executor(Protocol):
    """Runs :class:`RunSpec` s somewhere; ``capacity`` runs at a time make sense."""

    capacity: int

    def submit(self, spec: RunSpec) -> cf.Future[dict[str, Any]]:
        """Start ``spec``; the future holds the worker's result dict."""
        ...

    def recover(self) -> None:
        """Make the executor usable again after a worker died (e.g. a fresh process pool)."""
        ...

    def shutdown(self) -> None:
        """Stop every worker this executor started (cancelling what has not started)."""
        ...


class LocalPoolExecutor:
    """A pool of ``jobs`` worker processes on this machine (spawn: no state forked from the parent).

    Workers live for the whole sweep by default (``max_tasks_per_child=None``), so each runs the
    code it imported once; a checkout that changes during the sweep reaches only workers started
    after a crash (the ``commit`` column shows which).
    """

    def __init__(self, jobs: int | None = None, worker: Worker = execute_run, max_tasks_per_child: int | None = None):
        self.capacity = max(1, jobs or os.cpu_count() or 1)
        self._worker = worker
        self._max_tasks = max_tasks_per_child
        self._pool = self._new_pool()

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(self.capacity, mp_context=multiprocessing.get_context("spawn"),
                                      max_tasks_per_child=self._max_tasks)  # fmt: skip

    def submit(self, spec: RunSpec) -> cf.Future[dict[str, Any]]:
        return self._pool.submit(self._worker, spec)

    def recover(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = self._new_pool()

    def shutdown(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class InlineExecutor:
    """Every run in this process, when submitted (a crash ends the sweep: use it to debug)."""

    capacity = 1

    def __init__(self, worker: Worker = execute_run):
        self._worker = worker

    def submit(self, spec: RunSpec) -> cf.Future[dict[str, Any]]:
        future: cf.Future[dict[str, Any]] = cf.Future()
        try:
            future.set_result(self._worker(spec))
        except Exception as exc:
            future.set_exception(exc)
        return future

    def recover(self) -> None:
        pass

    def shutdown(self) -> None:
        pass


class DaskExecutor:
    """One Dask task per run, on the scheduler at ``address`` or on a local cluster started here.

    The local cluster (no ``address``) has ``jobs`` (default: the CPU count) single-threaded worker
    processes and binds only 127.0.0.1: scheduler, workers, nannies and the scheduler's HTTP routes
    (health and metrics; the dashboard itself would need bokeh) listen on loopback, the latter on an
    ephemeral port instead of the fixed 8787. Dask's own retries are off (``allowed-failures`` 0) there, so a run that
    kills its worker comes back to the sweep at once, which re-runs it alone and records the crash.
    On an existing cluster (``address``), what it allows is the cluster's business; ``capacity`` is
    ``jobs`` or the cluster's thread count. Needs ``pip install "dask[distributed]"``.
    """

    def __init__(self, jobs: int | None = None, address: str | None = None, worker: Worker = execute_run):
        try:
            import dask
            from dask.distributed import Client, LocalCluster
        except ImportError:
            reason = "--executor dask needs 'dask[distributed]' (pip install 'dask[distributed]')"
            raise ExecutorUnavailableError(f"{reason}; it is not a coloco dependency") from None
        self._cluster: Any = None
        if address:
            self._client = Client(address)
        else:
            n = max(1, jobs or os.cpu_count() or 1)
            with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
                self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                                             dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)  # fmt: skip
            self._client = Client(self._cluster)
        self._worker = worker
        self._submitted = itertools.count()
        self.capacity = max(1, jobs or sum(self._client.nthreads().values()))

    @property
    def worker_pids(self) -> list[int]:
        """PIDs of the cluster's worker processes (for checks; empty on a remote cluster)."""
        if self._cluster is None:
            return []
        return sorted(self._client.run(os.getpid).values())

    def submit(self, spec: RunSpec) -> cf.Future[dict[str, Any]]:
        future: cf.Future[dict[str, Any]] = cf.Future()
        # A key of its own per submission: a run re-submitted after a crash must not meet its erred task.
        key = f"coloco-run-{spec.key}-{next(self._submitted)}"
        task = self._client.submit(self._worker, spec, key=key, pure=False)

        def done(t: Any) -> None:
            try:
                future.set_result(t.result())
            except BaseException as exc:  # the task erred or its worker died (KilledWorker)
                future.set_exception(exc)

        task.add_done_callback(done)
        return future

    def recover(self) -> None:
        pass  # the nannies restart dead workers themselves

    def shutdown(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(name: str, jobs: int | None = None, address: str | None = None) -> Executor:
    """The executor called ``name`` (one of :data:`EXECUTORS`)."""
    if name == "local":
        return LocalPoolExecutor(jobs)
    if name == "inline":
        return InlineExecutor()
    if name == "dask":
        return DaskExecutor(jobs, address)
    raise ExecutorUnavailableError(f"unknown executor {name!r} (one of {', '.join(EXECUTORS)})")
