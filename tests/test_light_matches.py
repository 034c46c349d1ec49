"""The volumetric march's light matching (engine/gl/passes/volumetric.py): the pairwise
matrix of ``light_matches`` is ``same_light`` of every pair, tolerances included."""

from __future__ import annotations

import numpy as np

from umbra.engine.cone import Spotlight
from umbra.engine.gl.passes.volumetric import light_matches, same_light


def _lamp(pos, direction=(0.0, -1.0, 0.2), outer=0.5, inner=0.4, rng=6.0, intensity=3.0,
          color=(1.0, 0.9, 0.7)):
    return Spotlight(position=pos, direction=direction, outer_angle=outer, inner_angle=inner,
                     range=rng, intensity=intensity, color=color)


def test_light_matches_is_same_light_of_every_pair():
    base = _lamp((1.0, 2.0, 3.0))
    near = [_lamp((1.0 + 5e-7, 2.0, 3.0)),                 # within 1e-6: the same
            _lamp((1.0 + 2e-6, 2.0, 3.0)),                 # beyond: moved
            _lamp((1.0, 2.0, 3.0), outer=0.5 + 5e-10),     # angle within 1e-9: the same
            _lamp((1.0, 2.0, 3.0), outer=0.5 + 2e-9),      # beyond: not
            _lamp((1.0, 2.0, 3.0), color=(1.0, 0.9, 0.7 + 2e-9)),
            _lamp((1.0, 2.0, 3.0), intensity=3.0 + 1e-8),
            _lamp((1.0, 2.0, 3.0), direction=(0.0, -1.0, 0.2 + 3e-6)),
            _lamp((4.0, 2.0, 3.0)), base]
    a, b = [base, near[1], near[7]], near
    got = light_matches(a, b)
    want = np.array([[same_light(x, y) for y in b] for x in a])
    assert got.dtype == bool and got.shape == (3, len(b))
    assert np.array_equal(got, want)
    assert want[0].tolist() == [True, False, True, False, False, False, False, False, True]
    assert light_matches([], b).shape == (0, len(b)) and light_matches(a, []).shape == (3, 0)
