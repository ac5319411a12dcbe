"""What re-posing an animated glTF scene costs on the CPU: the skinning, morphing and node
transforms of `Scene.set_pose` (numpy), and rewriting the vertex buffers before the next frame.

    python -m benchmarks.gltf_pose_cost [--frames 40] [MODEL.glb ...]

Default models: the shipped CesiumMan, and a skinned grid of about 100k vertices made here
(two joints, every vertex weighted to both). Prints the median over `--frames` poses spread
over the first clip, with the machine's load average.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from kurv.engine.scene.loader import load_model

REPO = Path(__file__).resolve().parent.parent


def skinned_grid(path: Path, side: int = 317) -> Path:
    """A side x side vertex grid skinned to two joints (the second animated), as .glb."""
    import sys

    sys.path.insert(0, str(REPO / "tests"))
    from gltf_builder import GltfBuilder  # the tests' small glTF writer

    b = GltfBuilder()
    u = np.linspace(0, 2, side)
    xy = np.stack(np.meshgrid(u, u, indexing="ij"), -1).reshape(-1, 2)
    verts = np.c_[xy, np.zeros(len(xy))].astype(np.float32)
    i = np.arange(side - 1)
    a = (i[:, None] * side + i[None, :]).ravel()
    tris = np.concatenate([np.stack([a, a + side, a + 1], 1), np.stack([a + 1, a + side,
                                                                        a + side + 1], 1)])
    w1 = np.clip(verts[:, 0] - 0.5, 0, 1)
    weights = np.stack([1 - w1, w1, 0 * w1, 0 * w1], 1).astype(np.float32)
    joints = np.tile(np.array([0, 1, 0, 0], np.uint8), (len(verts), 1))
    prim = {"attributes": {"POSITION": b.accessor(verts), "JOINTS_0": b.accessor(joints, "u1",
                                                                               "VEC4"),
                           "WEIGHTS_0": b.accessor(weights)},
            "indices": b.accessor(tris.astype(np.uint32).reshape(-1, 1), "u4")}
    b.add("meshes", {"primitives": [prim]})
    ibm = np.stack([np.eye(4), np.eye(4)]).astype(np.float32)
    ibm[1][:3, 3] = [-1, 0, 0]
    b.add("skins", {"joints": [1, 2], "inverseBindMatrices": b.accessor(
        ibm.transpose(0, 2, 1).reshape(2, 16), type_="MAT4")})
    b.node(mesh=0, skin=0)
    b.node(children=[2])
    b.node(translation=[1, 0, 0])
    b.scene(0, 1)
    quats = np.array([[0, 0, 0, 1], [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)]], np.float32)
    b.add("animations", {"channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}],
                         "samplers": [{"input": b.accessor(np.array([[0], [2]], np.float32)),
                                       "output": b.accessor(quats)}]})
    return b.write_glb(path)


def measure(path: Path, frames: int) -> dict:
    scene = load_model(path)
    duration = scene.animation.clips[0][1] or 1.0
    times = []
    for k in range(frames):
        start = time.perf_counter()
        scene.set_pose(0, duration * (k + 0.5) / frames)
        times.append(time.perf_counter() - start)
    vertices = sum(len(b.vertices) for b in scene.batches)
    return {"vertices": vertices, "triangles": scene.triangle_count,
            "pose_ms": statistics.median(times) * 1e3,
            "upload_mb": sum(b.vertices.nbytes for b in scene.batches) / 1e6}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", type=Path)
    parser.add_argument("--frames", type=int, default=40)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        models = args.models or [REPO / "scenes/assets/cesium-man/CesiumMan.glb",
                                 skinned_grid(Path(tmp) / "grid.glb")]
        print(f"load average before: {os.getloadavg()[0]:.2f}")
        print("| model | vertices | triangles | set_pose (median ms) | vertex data per frame |")
        print("|---|---|---|---|---|")
        for path in models:
            m = measure(path, args.frames)
            print(f"| {path.name} | {m['vertices']} | {m['triangles']} | {m['pose_ms']:.1f} | "
                  f"{m['upload_mb']:.1f} MB |")
        print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
