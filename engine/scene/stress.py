"""Procedural stress scenes: small scenes built by code, each aimed at one way screen-space AO
fails.

The quality suite (benchmarks/quality_suite.py, docs/quality.md "The quality suite") scores every
AO effect on them against the ray-traced reference, beside the models. Every scene is built for
an AO radius of `DESIGN_RADIUS` = 1 world unit (the suite also runs it at 0.3x and 3x), with y up
and the floor, where there is one, at y = 0. Each family varies one length in units of that
radius, so the instances span the failure from "easy" to "hard":

  * fins: parallel plates on a floor, pitch 0.25, 0.5, 1 and 2 (thickness a quarter of the
    pitch, height 1): slots finer than a sampler's spacing (issue 19 (a)).
  * boxes: boxes stacked off-centre, and two bars interlocking through each other: separate
    parts in contact, whose faces meet at concave edges that are no crease of one surface.
  * plate: a thin plate (0.05 thick) over a floor at gaps 0.1 and 0.4: an occluder whose
    screen footprint is a thin edge.
  * rings: three bands standing 0.1 or 0.3 proud of a cylinder (a barrel's hoops).
  * recess: a lid 0.2 or 0.6 deep inside a rim (a barrel's top).
  * rod: a thin rod (radius 0.1) in front of a wall, its axis 0.5, 1.0 or 1.5 from it: at 1.5
    the rod is beyond the radius and the wall must stay open.
  * orb: a ball (radius 0.5) hovering 0.05 or 0.25 over a floor, seen from straight above: its
    contact shadow must be round (engine/reference/perceptual.py `contact_symmetry`).

Every surface carries its exact normals: flat faces their face normal, round ones the analytic
normal, so the G-buffer is as right as the reference. `write_scene` stores a scene as a .glb and
a scene file (.toml) that `kurv compare`, `kurv render` and the suite read like any other.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
import trimesh

DESIGN_RADIUS = 1.0  # world units: the AO radius every scene's lengths are chosen for
SECTIONS = 96  # segments around a round surface
FLOOR_HALF = 6.0  # half the side of the floor square


@dataclass
class StressScene:
    """One procedural scene.

    Attributes:
        name: unique, e.g. ``fins-p0.25`` (file names, case names).
        family: the failure class, e.g. ``fins``; instances of a family differ in `value`.
        value: the one length the family varies, in units of `DESIGN_RADIUS`.
        meshes: the parts, each with its vertex normals.
        camera: the ``[camera]`` table (eye, target, up, fov, near, far).
        facts: the geometry's defining numbers (pitch, gap, ...), for the tests.
        contact: for a contact-shadow scene, ``{"centre": point, "normal": n, "orb": radius}``
            (the foot of the orb on the floor); None otherwise.
    """

    name: str
    family: str
    value: float
    meshes: list[trimesh.Trimesh]
    camera: dict[str, Any]
    facts: dict[str, float] = field(default_factory=dict)
    contact: dict[str, Any] | None = None
    doc: str = ""


# -- mesh pieces (all with exact normals) ------------------------------------------------------


def _mesh(vertices, faces, normals, name: str) -> trimesh.Trimesh:
    mesh = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces), process=False)
    mesh.vertex_normals = np.asarray(normals, float)  # type: ignore[method-assign]  # a setter
    mesh.metadata["name"] = name
    return mesh


def _wound(faces: np.ndarray, vertices: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """`faces` with each triangle's winding turned to agree with its vertices' normals."""
    v = vertices[faces]
    cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    flip = np.einsum("ij,ij->i", cross, normals[faces].mean(axis=1)) < 0
    out = faces.copy()
    out[flip] = out[flip][:, ::-1]
    return out


def quads(corners: list[np.ndarray], normals: list[np.ndarray], name: str) -> trimesh.Trimesh:
    """Flat quads, each given by 4 corners in order around it and its normal."""
    vertices, vnormals, faces = [], [], []
    for i, (c, n) in enumerate(zip(corners, normals, strict=True)):
        vertices += list(np.asarray(c, float))
        vnormals += [np.asarray(n, float)] * 4
        faces += [[4 * i, 4 * i + 1, 4 * i + 2], [4 * i, 4 * i + 2, 4 * i + 3]]
    v, n = np.array(vertices), np.array(vnormals)
    return _mesh(v, _wound(np.array(faces), v, n), n, name)


def box(lo, hi, name: str, bottom: bool = False) -> trimesh.Trimesh:
    """The axis-aligned box [lo, hi] with flat faces (no bottom face unless asked: boxes stand
    on a floor)."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    faces = {
        (1, 0, 0): [[x1, y0, z0], [x1, y1, z0], [x1, y1, z1], [x1, y0, z1]],
        (-1, 0, 0): [[x0, y0, z0], [x0, y0, z1], [x0, y1, z1], [x0, y1, z0]],
        (0, 1, 0): [[x0, y1, z0], [x0, y1, z1], [x1, y1, z1], [x1, y1, z0]],
        (0, 0, 1): [[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]],
        (0, 0, -1): [[x0, y0, z0], [x0, y1, z0], [x1, y1, z0], [x1, y0, z0]],
    }
    if bottom:
        faces[(0, -1, 0)] = [[x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]]
    return quads([np.array(c) for c in faces.values()], [np.array(n) for n in faces], name)


def floor(name: str = "floor", half: float = FLOOR_HALF) -> trimesh.Trimesh:
    """The square y = 0, side 2 * half, normal +y."""
    h = half
    return quads([np.array([[-h, 0, -h], [-h, 0, h], [h, 0, h], [h, 0, -h]])],
                 [np.array([0, 1, 0])], name)


def tube(radius: float, y0: float, y1: float, name: str, inward: bool = False,
         centre=(0.0, 0.0)) -> trimesh.Trimesh:
    """The side of the cylinder x^2 + z^2 = radius^2 (about `centre` in x, z), y0 <= y <= y1,
    normals out (or in)."""
    phi = np.linspace(0, 2 * np.pi, SECTIONS, endpoint=False)
    ring = np.stack([np.cos(phi), np.zeros_like(phi), np.sin(phi)], axis=1)
    offset = np.array([centre[0], 0.0, centre[1]])
    v = np.concatenate([ring * radius + offset + [0, y0, 0], ring * radius + offset + [0, y1, 0]])
    n = np.concatenate([ring, ring]) * (-1.0 if inward else 1.0)
    s = SECTIONS
    faces = [[i, (i + 1) % s, i + s] for i in range(s)]
    faces += [[(i + 1) % s, (i + 1) % s + s, i + s] for i in range(s)]
    return _mesh(v, _wound(np.array(faces), v, n), n, name)


def annulus(inner: float, outer: float, y: float, name: str, up: bool = True) -> trimesh.Trimesh:
    """The flat ring inner <= sqrt(x^2 + z^2) <= outer at height y (a disk when inner = 0),
    normal +y (or -y)."""
    phi = np.linspace(0, 2 * np.pi, SECTIONS, endpoint=False)
    ring = np.stack([np.cos(phi), np.zeros_like(phi), np.sin(phi)], axis=1)
    s = SECTIONS
    if inner <= 0:
        v = np.concatenate([[[0.0, y, 0.0]], ring * outer + [0, y, 0]])
        faces = [[0, 1 + i, 1 + (i + 1) % s] for i in range(s)]
    else:
        v = np.concatenate([ring * inner + [0, y, 0], ring * outer + [0, y, 0]])
        faces = [[i, (i + 1) % s, i + s] for i in range(s)]
        faces += [[(i + 1) % s, (i + 1) % s + s, i + s] for i in range(s)]
    n = np.tile([0.0, 1.0 if up else -1.0, 0.0], (len(v), 1))
    return _mesh(v, _wound(np.array(faces), v, n), n, name)


def ball(radius: float, centre, name: str = "orb") -> trimesh.Trimesh:
    """A sphere with its exact normals."""
    ico = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    n = np.asarray(ico.vertices)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    v = n * radius + np.asarray(centre, float)
    return _mesh(v, _wound(np.asarray(ico.faces), v, n), n, name)


def _camera(eye, target, up=(0.0, 1.0, 0.0), fov: float = 45.0) -> dict[str, Any]:
    return {"eye": [float(x) for x in eye], "target": [float(x) for x in target],
            "up": [float(x) for x in up], "fov": fov, "near": 0.05, "far": 60.0}


# -- the families --------------------------------------------------------------------------


def fins(pitch: float) -> StressScene:
    """Parallel fins (planes x = const) on a floor: pitch `pitch`, thickness pitch / 4, height
    1, 6 long along z, over a width of about 6."""
    thickness, height, length = pitch / 4, 1.0, 6.0
    count = max(2, int(round(6.0 / pitch)))
    parts = [floor()]
    for i in range(count):
        x = (i - (count - 1) / 2) * pitch
        parts.append(box((x - thickness / 2, 0.0, -length / 2),
                         (x + thickness / 2, height, length / 2), f"fin{i}"))
    return StressScene(
        f"fins-p{pitch:g}", "fins", pitch, parts,
        _camera((0.6, 5.0, 4.2), (0.0, 0.2, 0.0), fov=50.0),
        facts={"pitch": pitch, "thickness": thickness, "gap": pitch - thickness,
               "height": height, "count": count},
        doc="parallel fins: slots finer than a sampler's spacing")


def boxes(kind: str) -> StressScene:
    """``stacked``: three boxes stacked off-centre on a floor; ``interlocking``: two bars
    crossing through each other, and a third resting across them."""
    parts = [floor()]
    if kind == "stacked":
        parts += [box((-1.5, 0.0, -1.5), (1.5, 1.0, 1.5), "base"),
                  box((-0.7, 1.0, -1.1), (1.2, 1.8, 0.6), "middle"),
                  box((-0.4, 1.8, -0.6), (0.5, 2.3, 0.3), "top")]
        facts = {"step": 0.8}
    else:
        parts += [box((-2.0, 0.0, -0.4), (2.0, 0.8, 0.4), "bar_x"),
                  box((-0.4, 0.0, -2.0), (0.4, 1.2, 2.0), "bar_z"),
                  box((-1.6, 0.8, -1.6), (-0.8, 1.4, 1.6), "rest")]
        facts = {"overlap": 0.4}
    return StressScene(f"boxes-{kind}", "boxes", 0.0 if kind == "stacked" else 1.0, parts,
                       _camera((4.2, 4.0, 5.0), (0.0, 0.6, 0.0), fov=50.0), facts=facts,
                       doc="separate parts in contact")


def plate(gap: float) -> StressScene:
    """A 3 x 3 plate, 0.05 thick, its underside `gap` above the floor (floating)."""
    thickness = 0.05
    parts = [floor(), box((-1.5, gap, -1.5), (1.5, gap + thickness, 1.5), "plate", bottom=True)]
    return StressScene(f"plate-g{gap:g}", "plate", gap, parts,
                       _camera((3.5, 2.4, 4.5), (0.0, 0.0, 0.0), fov=50.0),
                       facts={"gap": gap, "thickness": thickness},
                       doc="a thin plate over a floor")


def rings(proud: float) -> StressScene:
    """A cylinder (radius 1.5, height 4) on a floor with three bands 0.2 high at y = 1, 2, 3
    standing `proud` out of it."""
    radius, height, band = 1.5, 4.0, 0.2
    parts = [floor(), tube(radius, 0.0, height, "drum"), annulus(0.0, radius, height, "top")]
    for i, y in enumerate((1.0, 2.0, 3.0)):
        outer = radius + proud
        parts += [tube(outer, y - band / 2, y + band / 2, f"ring{i}"),
                  annulus(radius, outer, y + band / 2, f"ring{i}_top"),
                  annulus(radius, outer, y - band / 2, f"ring{i}_under", up=False)]
    return StressScene(f"rings-d{proud:g}", "rings", proud, parts,
                       _camera((4.5, 3.8, 5.5), (0.0, 1.8, 0.0), fov=50.0),
                       facts={"proud": proud, "band": band, "radius": radius},
                       doc="rings standing proud of a cylinder")


def recess(depth: float) -> StressScene:
    """A drum (radius 1.5, height 2) whose top is a lid of radius 1.3 sunk `depth` inside a rim
    0.2 wide."""
    outer, inner, height = 1.5, 1.3, 2.0
    parts = [floor(), tube(outer, 0.0, height, "drum"),
             annulus(inner, outer, height, "rim"),
             tube(inner, height - depth, height, "rim_inside", inward=True),
             annulus(0.0, inner, height - depth, "lid")]
    return StressScene(f"recess-d{depth:g}", "recess", depth, parts,
                       _camera((2.6, 5.2, 3.4), (0.0, 1.4, 0.0), fov=45.0),
                       facts={"depth": depth, "rim_width": outer - inner, "lid_radius": inner},
                       doc="a recess inside a rim")


def rod(distance: float) -> StressScene:
    """A vertical rod of radius 0.1 whose axis is `distance` in front of the wall z = 0."""
    rod_radius = 0.1
    wall = quads([np.array([[-5, -4, 0], [5, -4, 0], [5, 4, 0], [-5, 4, 0]])],
                 [np.array([0, 0, 1])], "wall")
    parts = [wall, tube(rod_radius, -3.0, 3.0, "rod", centre=(0.0, distance))]
    return StressScene(f"rod-s{distance:g}", "rod", distance, parts,
                       _camera((2.2, 0.6, 4.6), (0.0, 0.0, 0.2), fov=45.0),
                       facts={"distance": distance, "rod_radius": rod_radius,
                              "gap": distance - rod_radius},
                       doc="a rod in front of a wall")


def orb(gap: float) -> StressScene:
    """A ball of radius 0.5 hovering `gap` over a floor, seen from straight above."""
    radius = 0.5
    parts = [floor(), ball(radius, (0.0, radius + gap, 0.0))]
    return StressScene(f"orb-g{gap:g}", "orb", gap, parts,
                       _camera((0.0, 5.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov=40.0),
                       facts={"gap": gap, "orb_radius": radius},
                       contact={"centre": [0.0, 0.0, 0.0], "normal": [0.0, 1.0, 0.0],
                                "orb": radius},
                       doc="an orb hovering over a floor (its contact shadow must be round)")


# Each family with its instances, in increasing order of the length it varies (the order the
# split rule of docs/quality.md alternates over).
FAMILIES: dict[str, tuple[Callable[..., StressScene], tuple]] = {
    "fins": (fins, (0.25, 0.5, 1.0, 2.0)),
    "boxes": (boxes, ("stacked", "interlocking")),
    "plate": (plate, (0.1, 0.4)),
    "rings": (rings, (0.1, 0.3)),
    "recess": (recess, (0.2, 0.6)),
    "rod": (rod, (0.5, 1.0, 1.5)),
    "orb": (orb, (0.05, 0.25)),
}


def all_scenes() -> list[StressScene]:
    """Every instance of every family, families in `FAMILIES` order."""
    return [build(value) for build, values in FAMILIES.values() for value in values]


def scene(name: str) -> StressScene:
    """The instance called `name` (KeyError if there is none)."""
    for s in all_scenes():
        if s.name == name:
            return s
    raise KeyError(name)


def write_scene(stress: StressScene, folder: Path, size: tuple[int, int] = (320, 240)) -> Path:
    """Write `<name>.glb` and `<name>.toml` into `folder`; returns the scene file."""
    folder.mkdir(parents=True, exist_ok=True)
    tri = trimesh.Scene()
    for mesh in stress.meshes:
        tri.add_geometry(mesh, geom_name=mesh.metadata["name"])
    model = folder / f"{stress.name}.glb"
    model.write_bytes(tri.export(file_type="glb", include_normals=True))
    table = {"model": model.name, "size": list(size), "radius": DESIGN_RADIUS,
             "camera": stress.camera}
    path = folder / f"{stress.name}.toml"
    path.write_text(f"# {stress.doc} (engine/scene/stress.py, made by the quality suite)\n"
                    + tomli_w.dumps(table))
    return path
