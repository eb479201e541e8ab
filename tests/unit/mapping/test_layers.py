"""The fast layer primitives equal their scipy references exactly."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from optisight.mapping.layers import distance_m, grow_square


@pytest.mark.parametrize("seed", range(20))
def test_grow_square_equals_maximum_filter(seed: int) -> None:
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(3, 60, size=2))
    mask = rng.random(shape) < rng.uniform(0.0, 0.2)
    for k in (0, 1, 3, 7):
        expected = ndimage.maximum_filter(mask, size=2 * k + 1)
        assert np.array_equal(grow_square(mask, k), expected), (shape, k)


@pytest.mark.parametrize("seed", range(10))
def test_distance_m_equals_the_euclidean_distance_transform(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    mask = rng.random((rng.integers(5, 80), rng.integers(5, 80))) < 0.05
    mask[0, 0] = True
    expected = ndimage.distance_transform_edt(~mask) * 0.05
    assert np.allclose(distance_m(mask, 0.05), expected, rtol=0, atol=1e-12)


def test_distance_m_of_an_empty_mask_is_infinite() -> None:
    assert np.isinf(distance_m(np.zeros((4, 5), dtype=bool), 0.05)).all()
