"""A morph-target model with occlusion in every pose, for docs/motion.md's tables.

    python -m benchmarks.make_motion_scenes DIR

The Khronos morph samples (AnimatedMorphCube, SimpleMorph) are convex or flat in every pose:
their AO is 0 everywhere and scores nothing. `morph_fold.glb` is a square sheet (2 x 2, 48 x 48
quads) whose one morph target folds it into a V along x = 0 (the height of each vertex rises by
0.8 |x|) with a bump in each half, animated by a weight going 0 -> 1 -> 0 over 2 seconds
(LINEAR): the crease's occlusion opens and closes as the sheet folds. `morph_fold.toml` beside
it looks at it from above the crease, radius 0.25.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pygltflib

N = 48


def sheet() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions, triangle indices, the morph target's displacements) of the sheet."""
    s = np.linspace(-1.0, 1.0, N + 1)
    x, z = np.meshgrid(s, s)
    positions = np.stack([x, np.zeros_like(x), z], axis=-1).reshape(-1, 3)
    bumps = 0.25 * np.exp(-((np.abs(x) - 0.5) ** 2 + z ** 2) / 0.05)
    fold = np.stack([np.zeros_like(x), 0.8 * np.abs(x) + bumps, np.zeros_like(x)], axis=-1)
    i = np.arange(N)[:, None] * (N + 1) + np.arange(N)[None, :]
    quads = np.stack([i, i + 1, i + N + 2, i, i + N + 2, i + N + 1], axis=-1).reshape(-1, 3)
    return positions.astype(np.float32), quads.astype(np.uint32), fold.reshape(-1, 3).astype(
        np.float32)


def write(path: Path) -> Path:
    positions, indices, fold = sheet()
    times = np.array([0.0, 1.0, 2.0], np.float32)
    weights = np.array([0.0, 1.0, 0.0], np.float32)
    blobs = [indices.tobytes(), positions.tobytes(), fold.tobytes(), times.tobytes(),
             weights.tobytes()]
    offsets = np.cumsum([0] + [len(b) for b in blobs])
    g = pygltflib.GLTF2()
    g.buffers = [pygltflib.Buffer(byteLength=int(offsets[-1]))]
    targets = [pygltflib.ELEMENT_ARRAY_BUFFER, pygltflib.ARRAY_BUFFER, pygltflib.ARRAY_BUFFER,
               None, None]
    g.bufferViews = [pygltflib.BufferView(buffer=0, byteOffset=int(offsets[k]),
                                          byteLength=len(blobs[k]), target=targets[k])
                     for k in range(len(blobs))]
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    g.accessors = [
        pygltflib.Accessor(bufferView=0, componentType=pygltflib.UNSIGNED_INT,
                           count=indices.size, type=pygltflib.SCALAR),
        pygltflib.Accessor(bufferView=1, componentType=pygltflib.FLOAT, count=len(positions),
                           type=pygltflib.VEC3, min=lo.tolist(), max=hi.tolist()),
        pygltflib.Accessor(bufferView=2, componentType=pygltflib.FLOAT, count=len(fold),
                           type=pygltflib.VEC3, min=fold.min(axis=0).tolist(),
                           max=fold.max(axis=0).tolist()),
        pygltflib.Accessor(bufferView=3, componentType=pygltflib.FLOAT, count=3,
                           type=pygltflib.SCALAR, min=[0.0], max=[2.0]),
        pygltflib.Accessor(bufferView=4, componentType=pygltflib.FLOAT, count=3,
                           type=pygltflib.SCALAR),
    ]
    g.meshes = [pygltflib.Mesh(primitives=[pygltflib.Primitive(
        attributes=pygltflib.Attributes(POSITION=1), indices=0, targets=[{"POSITION": 2}])],
        weights=[0.0])]
    g.nodes = [pygltflib.Node(mesh=0)]
    g.scenes = [pygltflib.Scene(nodes=[0])]
    g.scene = 0
    g.animations = [pygltflib.Animation(
        name="fold", samplers=[pygltflib.AnimationSampler(input=3, output=4)],
        channels=[pygltflib.AnimationChannel(sampler=0, target=pygltflib.AnimationChannelTarget(
            node=0, path="weights"))])]
    g.set_binary_blob(b"".join(blobs))
    path.parent.mkdir(parents=True, exist_ok=True)
    g.save_binary(str(path))
    return path


SCENE = """model = "morph_fold.glb"
size = [320, 240]
radius = 0.25

[camera]
eye = [0.0, 2.2, 2.4]
target = [0.0, 0.3, 0.0]
fov = 45.0
near = 0.05
far = 20.0

[animation]
time = 0.0
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("folder", type=Path)
    args = parser.parse_args()
    print(f"wrote {write(args.folder / 'morph_fold.glb')}")
    (args.folder / "morph_fold.toml").write_text(SCENE)
    print(f"wrote {args.folder / 'morph_fold.toml'}")


if __name__ == "__main__":
    main()
