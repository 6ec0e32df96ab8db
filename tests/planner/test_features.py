"""Tile coding of normalised stimuli (the tile-coded critic's features)."""

from __future__ import annotations

import numpy as np
import pytest

from planner.features import TileCoder


def test_one_active_cell_per_tiling_and_features_sum_to_one():
    tc = TileCoder(3, tiles=5, tilings=8)
    assert not tc.hashed and tc.size == 8 * 6**3
    rng = np.random.default_rng(0)
    for x in rng.uniform(-0.2, 1.2, (50, 3)):  # outside the cube is clipped to it
        idx = tc.active(x)
        assert idx.shape == (8,) and len(set(idx.tolist())) == 8
        assert np.all((idx >= 0) & (idx < tc.size))
        # each tiling has a block of its own
        assert np.all(idx // 6**3 == np.arange(8))
        f = tc.features(x)
        assert f.sum() == pytest.approx(1.0) and np.count_nonzero(f) == 8


def test_resolution_is_a_cell_over_the_number_of_tilings():
    tc = TileCoder(1, tiles=4, tilings=4)  # cells of 1/4, resolution 1/16
    shared = [len(set(tc.active(np.array([0.5]))) & set(tc.active(np.array([0.5 + d]))))
              for d in (0.0, 1 / 16 + 1e-9, 2 / 16 + 1e-9, 0.25 + 1e-9)]
    assert shared == [4, 3, 2, 0]


def test_many_dimensions_are_hashed_into_max_size():
    tc = TileCoder(8, tiles=6, tilings=8, max_size=4096)
    assert tc.hashed and tc.size == 4096
    a, b = tc.active(np.full(8, 0.5)), tc.active(np.full(8, 0.5))
    assert np.array_equal(a, b) and np.all((a >= 0) & (a < 4096))
    assert tc.features(np.full(8, 0.5)).sum() == pytest.approx(1.0)
    far = tc.active(np.full(8, 0.05))
    assert len(set(a.tolist()) & set(far.tolist())) < 8


def test_bad_arguments_are_clear_errors():
    with pytest.raises(ValueError, match="tiles"):
        TileCoder(2, tiles=0, tilings=4)
    with pytest.raises(ValueError, match="tilings"):
        TileCoder(2, tiles=3, tilings=0)
    with pytest.raises(ValueError, match="expected a point of 2 values"):
        TileCoder(2, 3, 4).active(np.zeros(3))
