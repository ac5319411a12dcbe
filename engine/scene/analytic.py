"""Analytic scenes: simple shapes whose depth, normals, curvature and AO are known in closed
form, for the tests and the quality tables (benchmarks/make_analytic_scenes.py writes them as
.glb plus a scene file each into scenes/).

Scenes (all lengths in world units):
  * plane: the square z = 0 (side 8) facing a camera on the +z axis at distance 2.
  * sphere_outside: a sphere of radius 1 at the origin seen from distance 4 (convex, k = -1).
  * sphere_inside: the inside of a sphere of radius 1 seen from its centre (concave, k = +1).
  * cylinder_inside: the inside of an open cylinder of radius 1 and length 20 along y, seen from
    a point on its axis (k_max = +1 around it, k_min = 0 along it).
  * box_corner: the inside corner of a box: floor y = 0 and walls x = 0 and z = 0 (side 4),
    seen from the diagonal.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import trimesh

SPHERE_SUBDIVISIONS = 5  # 20480 faces; interpolated normals make the curvature exact anyway
CYLINDER_SECTIONS = 256


def plane() -> trimesh.Trimesh:
    """The square z = 0, side 8, normal +z."""
    v = np.array([[-4, -4, 0], [4, -4, 0], [4, 4, 0], [-4, 4, 0]], dtype=float)
    return _mesh(v, [[0, 1, 2], [0, 2, 3]], np.tile([0.0, 0.0, 1.0], (4, 1)))


def sphere(inside: bool) -> trimesh.Trimesh:
    """The unit sphere, with normals (and winding) facing out or in."""
    ico = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=1.0)
    v = np.asarray(ico.vertices)
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    faces = np.asarray(ico.faces)
    if inside:
        return _mesh(v, faces[:, ::-1], -v)
    return _mesh(v, faces, v)


def cylinder_inside(length: float = 20.0, rows: int = 8) -> trimesh.Trimesh:
    """The open cylinder x^2 + z^2 = 1, |y| <= length / 2, normals towards the axis."""
    phi = np.linspace(0, 2 * np.pi, CYLINDER_SECTIONS, endpoint=False)
    ys = np.linspace(-length / 2, length / 2, rows + 1)
    ring = np.stack([np.cos(phi), np.zeros_like(phi), np.sin(phi)], axis=1)
    v = np.concatenate([ring + [0, y, 0] for y in ys])
    n = np.concatenate([-ring for _ in ys])
    faces = []
    s = CYLINDER_SECTIONS
    for r in range(rows):
        for i in range(s):
            a, b = r * s + i, r * s + (i + 1) % s
            c, d = a + s, b + s
            faces += [[a, b, c], [b, d, c]]  # wound to face the axis
    return _mesh(v, faces, n)


def box_corner(side: float = 4.0) -> list[trimesh.Trimesh]:
    """Floor y = 0 and walls x = 0 and z = 0 meeting at the origin, each with its own normal."""
    s = side
    quads = {
        "floor": ([[0, 0, 0], [0, 0, s], [s, 0, s], [s, 0, 0]], [0, 1, 0]),
        "wall_x": ([[0, 0, 0], [0, s, 0], [0, s, s], [0, 0, s]], [1, 0, 0]),
        "wall_z": ([[0, 0, 0], [s, 0, 0], [s, s, 0], [0, s, 0]], [0, 0, 1]),
    }
    meshes = []
    for name, (v, n) in quads.items():
        m = _mesh(np.array(v, dtype=float), [[0, 1, 2], [0, 2, 3]], np.tile(n, (4, 1)))
        m.metadata["name"] = name
        meshes.append(m)
    return meshes


def _mesh(vertices, faces, normals) -> trimesh.Trimesh:
    mesh = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces), process=False)
    mesh.vertex_normals = np.asarray(normals, float)  # type: ignore[method-assign]  # a setter
    return mesh


SCENES: dict[str, dict[str, Any]] = {
    "plane": dict(meshes=lambda: [plane()],
                  camera=dict(eye=[0.0, 0.0, 2.0], target=[0.0, 0.0, 0.0], fov=45.0,
                              near=0.1, far=10.0),
                  doc="The plane z = 0 facing the camera at distance 2: depth 2, normal +z."),
    "sphere_outside": dict(meshes=lambda: [sphere(inside=False)],
                           camera=dict(eye=[0.0, 0.0, 4.0], target=[0.0, 0.0, 0.0], fov=40.0,
                                       near=0.5, far=10.0),
                           doc="A unit sphere seen from outside: k_max = k_min = -1, AO 0."),
    "sphere_inside": dict(meshes=lambda: [sphere(inside=True)],
                          camera=dict(eye=[0.0, 0.0, 0.0], target=[0.0, 0.0, -1.0], fov=60.0,
                                      near=0.05, far=4.0),
                          doc="The inside of a unit sphere from its centre: k = +1; "
                          "cosine AO (r/2)^2, quadric AO c*(r)^2."),
    "cylinder_inside": dict(meshes=lambda: [cylinder_inside()],
                            camera=dict(eye=[0.0, 0.0, 0.0], target=[0.0, 0.0, -1.0], fov=60.0,
                                        near=0.05, far=30.0),
                            doc="The inside of a unit cylinder along y from its axis: "
                            "k_max = +1, k_min = 0."),
    "box_corner": dict(meshes=box_corner,
                       camera=dict(eye=[7.0, 6.0, 8.0], target=[1.5, 1.1, 1.6], fov=50.0,
                                   near=0.1, far=20.0),
                       doc="The inside corner of a box (floor and two walls, side 4)."),
}
SIZE = (320, 240)


def write_model(name: str, path: Path) -> Path:
    """Write the meshes of analytic scene `name` as one .glb (exact normals) at `path`."""
    scene = trimesh.Scene()
    for i, mesh in enumerate(SCENES[name]["meshes"]()):
        scene.add_geometry(mesh, geom_name=mesh.metadata.get("name", f"{name}_{i}"))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(scene.export(file_type="glb", include_normals=True))
    return path
