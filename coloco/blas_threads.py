# SPDX-License-Identifier: Apache-2.0
"""One BLAS thread per process, unless the user chose a number.

coloco's matrices are small (22 × 22 in the whole-body QP, at most a few hundred rows in the
supervisor's linearisation), and a run already keeps several processes busy. OpenBLAS's worker
threads then only contend: measured on the 2-core machine under load (docs/BENCHMARKS.md), the
N = 16 linearisation took 194 ms with OpenBLAS's default threads and 1.3 ms with one. The variable
must be set before numpy is first imported; processes spawned afterwards inherit it.
"""

from __future__ import annotations

import os

#: The environment variable OpenBLAS (numpy's and scipy's bundled BLAS) reads its thread count from.
BLAS_THREADS_VARIABLE = "OPENBLAS_NUM_THREADS"


def single_threaded_blas() -> None:
    """Set ``OPENBLAS_NUM_THREADS=1`` unless it is set already (no effect once numpy is imported)."""
    os.environ.setdefault(BLAS_THREADS_VARIABLE, "1")
