# SPDX-License-Identifier: Apache-2.0
"""A sparse matrix with a fixed sparsity pattern whose values are refilled in place.

PIQP's ``SparseSolver.update`` silently returns wrong results if the pattern changes
(FIELD-NOTES), so every matrix coloco hands to it is built once from a list of blocks and then
only has its values rewritten. Blocks are registered with :meth:`FixedPattern.add_block`
(dense rectangles, explicit zeros kept) or :meth:`FixedPattern.add_entries`; each returns a
slot through which :meth:`FixedPattern.set` writes new values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Slot:
    """Where one registered block's values live in the COO value vector."""

    start: int
    stop: int
    shape: tuple[int, ...]


class FixedPattern:
    """Collects blocks, then freezes them into a CSC matrix with a value permutation."""

    def __init__(self, n_rows: int, n_cols: int):
        self.shape = (n_rows, n_cols)
        self._rows: list[Array] = []
        self._cols: list[Array] = []
        self._vals: list[Array] = []
        self._n = 0
        self._frozen = False
        self.matrix: sp.csc_matrix | None = None
        self._perm: NDArray[np.int64] | None = None
        self._coo_vals: Array | None = None

    def add_block(self, row0: int, col0: int, values: Array) -> Slot:
        """Register a dense block with its top-left corner at (row0, col0)."""
        v = np.atleast_2d(np.asarray(values, float))
        r, c = np.meshgrid(np.arange(v.shape[0]) + row0, np.arange(v.shape[1]) + col0, indexing="ij")
        return self.add_entries(r.ravel(), c.ravel(), v.ravel(), shape=v.shape)

    def add_entries(self, rows: Array, cols: Array, values: Array, shape: tuple[int, ...] | None = None) -> Slot:
        """Register individual entries (rows, cols, values), all of one length."""
        if self._frozen:
            raise RuntimeError("pattern already frozen")
        rows, cols = np.asarray(rows, np.int64).ravel(), np.asarray(cols, np.int64).ravel()
        values = np.asarray(values, float).ravel()
        if not (len(rows) == len(cols) == len(values)):
            raise ValueError("rows, cols and values must have one length")
        slot = Slot(self._n, self._n + len(values), shape or (len(values),))
        self._rows.append(rows)
        self._cols.append(cols)
        self._vals.append(values)
        self._n += len(values)
        return slot

    def freeze(self) -> sp.csc_matrix:
        """Build the CSC matrix; duplicate (row, col) entries are a programming error."""
        rows, cols = np.concatenate(self._rows), np.concatenate(self._cols)
        keys = rows * self.shape[1] + cols
        if len(np.unique(keys)) != len(keys):
            raise ValueError("duplicate entries in a fixed pattern")
        order = np.lexsort((rows, cols))  # CSC order: by column, then row
        self._perm = order
        self._coo_vals = np.concatenate(self._vals)
        indptr = np.zeros(self.shape[1] + 1, np.int64)
        np.add.at(indptr, cols + 1, 1)
        self.matrix = sp.csc_matrix(
            (self._coo_vals[order], rows[order], np.cumsum(indptr)), shape=self.shape
        )
        self._frozen = True
        return self.matrix

    def data_index(self, slot: Slot) -> NDArray[np.int64]:
        """Positions in ``matrix.data`` of a slot's values, in the slot's shape: writing
        ``matrix.data[index] = values`` is :meth:`set` + :meth:`commit` for that slot alone."""
        assert self._perm is not None, "freeze() first"
        where = np.empty(self._n, np.int64)
        where[self._perm] = np.arange(self._n)
        return where[slot.start : slot.stop].reshape(slot.shape)

    def set(self, slot: Slot, values: Array) -> None:
        """Overwrite a slot's values (call :meth:`commit` after the last one)."""
        assert self._coo_vals is not None, "freeze() first"
        self._coo_vals[slot.start : slot.stop] = np.asarray(values, float).ravel()

    def commit(self) -> sp.csc_matrix:
        """Write the slot values into the CSC matrix's data (pattern unchanged) and return it."""
        assert self.matrix is not None and self._perm is not None and self._coo_vals is not None
        self.matrix.data[:] = self._coo_vals[self._perm]
        return self.matrix
