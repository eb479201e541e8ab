"""Scoring every shift of a point from one patch of a finer field gives the values bilinear
interpolation of the field gives at each shifted point."""

from __future__ import annotations

import numpy as np
import pytest

from optisight.mapping import ObstacleMap
from optisight.mapping.likelihood import sample_field, sample_shifted


def _map() -> ObstacleMap:
    m = ObstacleMap(center_xy=(0.0, 0.0))
    rng = np.random.default_rng(3)
    for xy in rng.uniform(-2.0, 2.0, size=(40, 2)):
        m.mark_obstacle(xy, 0.1)
    m.mark_obstacle((4.95, 4.95), 0.05)  # a cell at the window's corner
    return m


@pytest.mark.parametrize(("steps", "step_m"), [(2, 0.025), (3, 0.05), (1, 0.025), (2, 0.03)])
def test_every_shift_matches_the_field_at_the_shifted_point(steps, step_m) -> None:
    m = _map()
    clearance = m.clearance_m("any")
    rng = np.random.default_rng(7)
    _, y0, x1, y1 = m.bounds()
    inside = rng.uniform(-2.5, 2.5, size=(3, 50, 2))
    edge = rng.uniform([x1 - 0.2, y1 - 0.2], [x1 + 0.2, y1 + 0.2], size=(3, 10, 2))
    far = np.broadcast_to([x1 + 3.0, y0 - 3.0], (3, 2, 2))  # outside the window: 0
    xy = np.concatenate([inside, edge, far], axis=1)
    got = sample_shifted(clearance, 0.05, m, xy, steps, step_m)
    shifts = np.arange(-steps, steps + 1) * step_m
    sx, sy = np.meshgrid(shifts, shifts, indexing="ij")
    sxy = np.stack([sx.ravel(), sy.ravel()], -1)
    want = sample_field(clearance, 0.05, m, xy[:, None] + sxy[None, :, None])
    assert got.shape == want.shape == (3, len(sxy), xy.shape[1])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.all(got[:, :, -2:] == 0.0) and got.max() > 0.9  # near a cell: close to 1
