import numpy as np
import pytest
from test_area_horizon import _stress
from kurv.engine.reference import perceptual
from kurv.engine.reference.raytrace import primary_hits
from kurv.tools.options import parse_override


@pytest.mark.parametrize("size", [(320, 240), (640, 480)])
@pytest.mark.parametrize("res", ["full", "half"])
@pytest.mark.parametrize("inter", ["4x4", "2x2"])
def test_orb(render, tmp_path, size, res, inter):
    built, scene, rays = _stress("orb-g0.05", tmp_path)
    ov = [parse_override(s) for s in ("curvature_ao.radius=1.0", f"curvature_ao.resolution={res}", f"curvature_ao.interleave={inter}")]
    r = render(scene, exports=("ao_raw",), size=size, effect="curvature_ao", overrides=ov)
    ao = r.arrays["ao_raw"].astype(np.float64)
    hits = primary_hits(rays, r.camera, size)
    c = built.contact
    sym = perceptual.contact_symmetry(ao, hits.points, hits.mask, c["centre"], c["normal"], c["orb"] + 0.35, 0.1)
    print("ORB", size, res, inter, sym["mean"], sym["spread"])
