"""The mixed drivers' inlined kernels (umbra.game.world.compiled.mixed.inlined): the same
function, the same numbers; the drivers themselves are checked bit for bit against
each world stepped alone in tests/test_mixed_batch.py."""

import numpy as np

from umbra.game.world.compiled import mixed, sight
from umbra.game.world.compiled.common import CONSTANTS


def test_an_inlined_kernel_is_the_kernel_compiled_again():
    f = mixed.inlined(sight.expose_range)
    assert f.py_func is sight.expose_range.py_func
    assert f.targetoptions.get("inline") == "always"


def test_an_inlined_kernel_gives_the_kernels_numbers():
    rng = np.random.default_rng(0)
    B, L = 7, 5
    e, playing = rng.random((B, L, 3)), rng.random(B) < 0.7
    cs = np.zeros(2, CONSTANTS)
    cs["ambient"] = 0.03, 0.11
    outs = []
    for kernel in (sight.expose_range, mixed.inlined(sight.expose_range)):
        ept, exposure = np.zeros((B, 3)), np.zeros(B)
        kernel(1, 6, 1, playing, e, cs, ept, exposure)
        outs.append((ept, exposure))
    for a, b in zip(*outs):
        assert a.tobytes() == b.tobytes()
