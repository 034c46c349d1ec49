"""UMBRA_RENDER (umbra.game.view.overrides): preset fields changed for a play run, errors in one line."""

import pytest

from umbra.engine.gl.settings import PRESETS
from umbra.game.view.overrides import with_overrides


def test_fields_are_set_in_their_own_types_and_the_rest_kept():
    medium = PRESETS["medium"]
    s = with_overrides(medium, "upscale_sharp_from=1.0, fxaa=true,ao_samples=6,upscale=stretch")
    assert (s.upscale_sharp_from, s.fxaa, s.ao_samples, s.upscale) == (1.0, True, 6, "stretch")
    assert isinstance(s.ao_samples, int) and s.shadow_size == medium.shadow_size
    assert with_overrides(medium, "") is medium and with_overrides(medium, None) is medium


@pytest.mark.parametrize("text, words", [
    ("no_such=1", "UMBRA_RENDER: no_such: no such render setting"),
    ("fxaa=maybe", "UMBRA_RENDER: fxaa: 'maybe' is not true/false/1/0"),
    ("ao_samples=lots", "UMBRA_RENDER: ao_samples: 'lots' is not a valid int"),
    ("fxaa", "UMBRA_RENDER: 'fxaa': want FIELD=VALUE"),
    ("upscale_sharp_from=0.5", "UMBRA_RENDER: upscale_sharp_from must be >= 1, got 0.5"),
])
def test_bad_overrides_fail_in_one_line_naming_the_field(text, words):
    with pytest.raises(ValueError) as info:
        with_overrides(PRESETS["medium"], text)
    assert str(info.value) == words and "\n" not in str(info.value)
