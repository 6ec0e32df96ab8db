"""Tile coding of normalised stimuli: the features of a linear critic that sees the state.

A :class:`TileCoder` covers the unit cube ``[0, 1]^d`` with ``tilings`` grids of ``tiles``
cells per dimension, each grid displaced by a fraction of a cell along the asymmetric
direction ``(1, 3, 5, ...)`` (Sutton and Barto 2018, section 9.5.4), so that ``tilings``
overlapping grids give a resolution of ``1 / (tiles * tilings)`` per dimension while every
point activates exactly one cell of each grid.  A point's feature vector has ``1 / tilings``
at its active cells and 0 elsewhere: it sums to 1 whatever the number of tilings, so a
learning rate means the same for every tile coder.  When the grids would hold more than
``max_size`` cells in all (many dimensions), the cells are hashed into ``max_size`` slots.
"""

from __future__ import annotations

import numpy as np

from rulebase.constraints import Interval, check
from rulebase.types import FloatArray, IntArray

__all__ = ["TileCoder"]

# large odd multipliers of the hash of a cell's coordinates (when the grids are hashed)
_PRIMES = np.array([0x9E3779B1, 0x85EBCA77, 0xC2B2AE3D, 0x27D4EB2F, 0x165667B1, 0xD3A2646C,
                    0xFD7046C5, 0xB55A4F09], dtype=np.uint64)


class TileCoder:
    """Tile coding of points of ``[0, 1]^n_dims`` (values outside are clipped to it).

    Parameters
    ----------
    n_dims : int
        Dimensions of a point (>= 1).
    tiles : int
        Cells per dimension of one grid (>= 1); a grid has ``tiles + 1`` cells per dimension
        so that every displaced grid still covers the cube.
    tilings : int
        Number of displaced grids (>= 1).
    max_size : int
        Largest number of features; beyond it the cells are hashed into this many slots.

    Attributes
    ----------
    size : int
        Length of a feature vector.
    hashed : bool
        Whether cells are hashed.

    Examples
    --------
    >>> tc = TileCoder(2, tiles=4, tilings=8)
    >>> f = tc.features(np.array([0.3, 0.7]))
    >>> float(f.sum()), int((f > 0).sum())
    (1.0, 8)
    """

    __slots__ = ("_blocks", "_value", "hashed", "n_dims", "offsets", "size", "strides", "tiles",
                 "tilings")

    def __init__(self, n_dims: int, tiles: int, tilings: int, max_size: int = 2**16) -> None:
        self.n_dims = check(n_dims, Interval(int, 1, None), "TileCoder n_dims")
        self.tiles = check(tiles, Interval(int, 1, None), "TileCoder tiles")
        self.tilings = check(tilings, Interval(int, 1, None), "TileCoder tilings")
        max_size = check(max_size, Interval(int, 1, None), "TileCoder max_size")
        per = self.tiles + 1
        cells = per ** self.n_dims
        self.hashed = cells * self.tilings > max_size
        self.size = max_size if self.hashed else cells * self.tilings
        # tiling i is displaced by i * (2j + 1) / tilings of a cell along dimension j
        disp = (np.arange(self.tilings)[:, None] * (2 * np.arange(self.n_dims) + 1)[None, :])
        self.offsets = (disp % self.tilings) / (self.tilings * self.tiles)
        self.strides = per ** np.arange(self.n_dims)
        self._blocks = np.arange(self.tilings) * cells  # the first index of each tiling's cells
        self._value = np.full(self.tilings, 1.0 / self.tilings)  # sparse's values, unhashed
        self._value.flags.writeable = False

    def active(self, x: FloatArray) -> IntArray:
        """The index of the active feature of each tiling, shape ``(tilings,)``."""
        z = np.asarray(x, dtype=np.float64).reshape(-1)
        if z.shape != (self.n_dims,):
            raise ValueError(f"TileCoder: expected a point of {self.n_dims} values, but got "
                             f"shape {np.shape(x)}")
        z = np.minimum(np.maximum(z, 0.0), 1.0)  # np.clip's values (NaN kept), cheaper
        cell = np.floor((z[None, :] + self.offsets) * self.tiles).astype(np.int64)
        if not self.hashed:
            return cell @ self.strides + self._blocks
        primes = _PRIMES[np.arange(self.n_dims + 1) % _PRIMES.size]
        keys = cell.astype(np.uint64) * primes[None, :self.n_dims]
        h = np.bitwise_xor.reduce(keys, axis=1) ^ (np.arange(self.tilings, dtype=np.uint64)
                                                   * primes[self.n_dims])
        return (h % np.uint64(self.size)).astype(np.int64)

    def features(self, x: FloatArray) -> FloatArray:
        """The feature vector of ``x``: ``1 / tilings`` at each active cell (a hashed
        collision adds), shape ``(size,)``, summing to 1."""
        f = np.zeros(self.size)
        np.add.at(f, self.active(x), 1.0 / self.tilings)
        return f

    def sparse(self, x: FloatArray) -> tuple[IntArray, FloatArray]:
        """The nonzero entries of :meth:`features`: their indices (distinct, ascending) and
        values, each value the same float as ``features(x)`` holds there (unhashed, the
        values are one read-only array shared by every call).

        Examples
        --------
        >>> idx, val = TileCoder(1, tiles=2, tilings=2).sparse(np.array([0.3]))
        >>> idx.tolist(), val.tolist()
        ([0, 4], [0.5, 0.5])
        """
        active = self.active(x)
        if not self.hashed:  # one cell per tiling, each in its own block of indices, the
            # blocks in tiling order: distinct and ascending already
            return active, self._value
        index, inverse = np.unique(active, return_inverse=True)
        value = np.zeros(index.size)
        np.add.at(value, inverse, 1.0 / self.tilings)  # the same sums as features()
        return index, value
