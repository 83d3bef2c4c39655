# SPDX-License-Identifier: Apache-2.0
"""Test-session setup: one BLAS thread per process, as the ``coloco`` command has (coloco/blas_threads.py);
set before any test module imports numpy, and inherited by the processes the tests spawn."""

from coloco.blas_threads import single_threaded_blas

single_threaded_blas()
