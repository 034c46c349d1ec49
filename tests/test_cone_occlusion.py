"""umbra.engine.occlusion at the edge of its accepted domain (|coordinate| <= 1e150 m, the
float64 limit of umbra.engine.cone): answers there are exact, beyond it calls raise."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.cone import MAX_MAGNITUDE_F64, Spotlight
from umbra.engine.occlusion import Occluders, lit_exposure, visibility

LIM = MAX_MAGNITUDE_F64


def test_segment_visible_at_the_limit():
    occ = Occluders([[-1e149, 0, 0], [1e149, 1e149, 1e149]],
                    [[1e149, 1, 1], [2e149, 2e149, 2e149]])
    a = np.array([[-LIM, 0.5, 0.5], [-LIM, 5, 0.5], [-LIM, -LIM, -LIM], [LIM, -LIM, LIM]])
    b = np.array([[LIM, 0.5, 0.5], [LIM, 5, 0.5], [LIM, LIM, LIM], [-LIM, LIM, -LIM]])
    np.testing.assert_array_equal(occ.segment_visible(a, b), [0.0, 1.0, 0.0, 1.0])


def test_beyond_the_limit_raises():
    occ = Occluders([[-1, -1, -1]], [[1, 1, 1]])
    # used to overflow b - a to inf and report this blocked segment as visible
    with pytest.raises(ValueError, match="accepted domain"):
        occ.segment_visible([[-1e308, 0, 0]], [[1e308, 0, 0]])
    with pytest.raises(ValueError, match="accepted domain"):
        Occluders([[-1e200, 0, 0]], [[1, 1, 1]])
    far = Spotlight(position=[1e200, 0, 0], direction=[-1, 0, 0], outer_angle=0.5,
                    inner_angle=0.4, range=1.0)
    with pytest.raises(ValueError, match="accepted domain"):
        visibility(occ, far, [[0, 0, 0]])
    # skipped by the range test or not, a light out of the domain is an error
    with pytest.raises(ValueError, match="accepted domain"):
        lit_exposure(occ, [far], [[0, 0, 0]])
    wide = Spotlight(position=[0, 5, 0], direction=[0, -1, 0], outer_angle=0.5,
                     inner_angle=0.4, range=1e200)
    with pytest.raises(ValueError, match="range beyond"):
        lit_exposure(None, [wide], [[0, 0, 0]])


def test_lit_exposure_at_the_limit():
    L = Spotlight(position=[-LIM, 0, 0], direction=[1, 0, 0], outer_angle=0.5,
                  inner_angle=0.4, range=LIM, intensity=1e300)
    pts = np.array([[-0.5 * LIM, 0, 0], [LIM, LIM, -LIM]])
    occ = Occluders([[-0.7 * LIM, -1, -1]], [[-0.6 * LIM, 1, 1]])
    e_free = lit_exposure(None, [L], pts)
    assert np.all(np.isfinite(e_free)) and e_free[0] > 0 and e_free[1] == 0
    np.testing.assert_array_equal(lit_exposure(occ, [L], pts), [0.0, 0.0])
