"""What every AO effect must do, whatever its method: surfaces nothing occludes are open.

Parametrised over the registry, so an effect added to effects/ is checked without a new test.
"""

from __future__ import annotations

import pytest
from ao_helpers import GRAZING_PLANE, max_open_surface_occlusion

from kurv.effects import ao_effect_names, registry
from kurv.engine.params import specs

AO_EFFECTS = ao_effect_names()


def _unbiased(effect: str) -> dict:
    """Parameters that turn off an effect's bias against self-occlusion, if it has one."""
    names = {s.name for s in specs(registry()[effect].Params)}
    return {"bias": 0.0} if "bias" in names else {}


@pytest.mark.parametrize("effect", AO_EFFECTS)
@pytest.mark.parametrize("scene", ["plane.toml", "sphere_outside.toml"])
@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_flat_and_convex_surfaces_are_open(render, effect, scene, radius):
    assert max_open_surface_occlusion(render, effect, scene, radius=radius,
                                      **_unbiased(effect)) < 0.02


@pytest.mark.parametrize("effect", AO_EFFECTS)
def test_a_plane_seen_at_a_grazing_angle_is_open(render, effect):
    assert max_open_surface_occlusion(render, effect, "plane.toml", GRAZING_PLANE, radius=0.5,
                                      **_unbiased(effect)) < 0.02
