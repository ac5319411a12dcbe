"""The G-buffer pass: rasterises the scene into the targets the frame's later passes read.

It writes only what is asked of it (`GBufferPass.add`'s ``inputs``, gathered by the frame recipe
from the AO effect, the blur, the view and the exports), each in the narrowest format that keeps
its readers exact (docs/performance.md, "A lean frame"):

  * ``zbuffer``: the hardware depth attachment, always (full-screen passes depth-test against it
    to skip the background).
  * ``normal_depth`` asked: ``normal`` is RGBA32F, the view-space unit normal facing the camera
    in xyz and the linear depth d = -z_view (world units, 0 on the background) in w: the
    curvature estimators read both in one fetch and differentiate the normal, so it is full
    float (half floats, 11-bit mantissa, put a noise floor of about 2.4e-4 x focal length /
    depth under the curvature: 5-30 % on a unit sphere at 320x240 to 1280x960). Every reader of
    ``depth`` then reads this w (`GBuffer.depth_channel`): there is no second depth target.
  * else ``normal`` asked: RGBA16F, the normal in xyz (w: the depth, in half precision, unread).
    SSAO, HBAO and GTAO only orient a kernel or a tangent plane with it; its 11-bit mantissa
    moves their images by less than their own noise (measured in docs/performance.md).
  * else ``depth`` asked: R32F linear depth.
  * ``albedo`` asked (the lit and albedo views): RGBA16F, the linear base colour (factor x
    texture x vertex colour) in rgb and, in a, (1 + max(0, n.l)) / 2 for the composite's key
    light l: a = 0 marks the background, so the composite reads one texel for the surface, its
    light and its coverage. n is the shading normal (normal-mapped where the material has a
    normal texture), so normal maps light the surface.
  * glTF materials: alpha MASK fragments below the cutoff are discarded (no target sees them),
    single-sided batches are back-face culled, and only textured batches sample a texture.

The AO effects read the **geometric** normal: the interpolated vertex normal, not the
normal-mapped one (the ray-traced reference sees the geometry, not the normal texture), unless
the AO effect's ``normal_map`` parameter asks for the mapped one (``ao_normal_map``).

The ``surface`` extra (`SURFACE_EXTRA`): the glTF material's emissive colour and baked
occlusion (its occlusionTexture), written when the frame shows or lights with them.

The ``motion`` extra (`MOTION_EXTRA`), written when it is exported or an AO effect accumulates
over an animated scene: per pixel the screen motion of the surface point it shows since the
previous frame, in pixels (x right, y up: this pixel's centre minus where the point was), in
xy, and the point's linear depth in the previous frame in z (the temporal pass's disocclusion
test); RGBA32F, 0 on the background. Both camera motion (the frame's previous view-projection)
and the motion of the surface (an animated scene's previous vertex positions,
``in_prev_position``) are in it.

Extra outputs: an AO effect may ask the pass to write more targets while it rasterises
(`AOEffect.gbuffer_extras`), each a `GBufferExtra`: a resource name, its descriptor and the
other defines of the shaders/gbuffer.frag variant that writes it. The pass gives every output,
fixed or extra, its fragment output location in one place (`GBufferPass.add`): in the order
written, as ``<NAME>_LOCATION`` beside ``WRITE_<NAME>``, which the shader's
``layout(location = <NAME>_LOCATION)`` reads.

What the pass made is a `GBuffer`: a frozen value with a field per fixed target and a lookup by
`GBufferExtra` for the extras, which every later pass is handed (the AO effects, their blur, the
half-resolution downsample, the temporal accumulation, the composite), so that a misspelt
target is a type error, and one the frame did not ask for a clear error when the frame is
declared.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal, get_args

from kurv.engine.render.effect import Effect
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.gpu_scene import MaterialVariant
from kurv.engine.render.graph import PassContext
from kurv.engine.render.resources import TextureDesc

# What a later pass can ask of the G-buffer (`GBufferPass.add`'s inputs): a misspelt one is a
# type error in an effect's `gbuffer_inputs`.
GBufferInput = Literal["depth", "normal", "normal_depth", "albedo"]
INPUTS: tuple[GBufferInput, ...] = get_args(GBufferInput)
DEPTH = TextureDesc(1, "f4")
NORMAL_DEPTH = TextureDesc(4, "f4")  # normal xyz, linear depth w
NORMAL = TextureDesc(4, "f2")  # normal xyz
ALBEDO = TextureDesc(4, "f2")  # base colour rgb, (1 + key light cosine) / 2 in a, 0 = background
SURFACE = TextureDesc(4, "f2")  # glTF emissive RGB (linear, may exceed 1) and baked occlusion
# Full float: motion vectors of a few hundred pixels keep 1e-4 px, and the previous depth the
# relative precision of ``depth`` (RGB32F is not colour-renderable in GL 3.3, hence RGBA).
MOTION = TextureDesc(4, "f4")
ZBUFFER = TextureDesc(depth=True)
PLAIN = MaterialVariant()


@dataclass(frozen=True)
class GBufferExtra:
    """An extra target of the G-buffer pass: what it is called (``curvature``: the shader's
    ``WRITE_CURVATURE`` and ``CURVATURE_LOCATION``, which the pass sets) and looks like, and the
    other defines of the gbuffer.frag variant that writes it."""

    name: str
    desc: TextureDesc
    defines: Mapping[str, Any] = field(default_factory=dict)


SURFACE_EXTRA = GBufferExtra("surface", SURFACE)
MOTION_EXTRA = GBufferExtra("motion", MOTION)


class MissingTargetError(LookupError):
    """A pass reads a G-buffer target the frame did not have the G-buffer pass write (a
    declaration error: its `gbuffer_inputs` or `gbuffer_extras` does not ask for it)."""


@dataclass(frozen=True)
class GBuffer:
    """The G-buffer's resources in the frame's graph, as `GBufferPass.add` (or the half-size
    copy, effects/half_resolution.py) made them: a field per target that may be written and
    a lookup for the extras; reading one that was not asked for raises `MissingTargetError`.

    Attributes:
        zbuffer: the depth attachment, always (passes depth-test against it).
        depth_target, normal_target, albedo_target: the resources of ``depth``, ``normal`` and
            ``albedo``, None where not written (read them as `depth`, `normal`, `albedo`).
            ``depth`` names the ``normal`` resource when that is the RGBA32F normal and depth.
        extras: the extras' resources by `GBufferExtra` name (read them with `extra`).
    """

    zbuffer: str
    depth_target: str | None = None
    normal_target: str | None = None
    albedo_target: str | None = None
    extras: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # frozen all the way down: a pass handed the G-buffer cannot add to its extras
        object.__setattr__(self, "extras", MappingProxyType(dict(self.extras)))

    @property
    def depth(self) -> str:
        """The linear depth's resource (in its `depth_channel`)."""
        return self._written("depth", self.depth_target)

    @property
    def normal(self) -> str:
        """The view-space normal's resource (xyz)."""
        return self._written("normal", self.normal_target)

    @property
    def albedo(self) -> str:
        """The base colour and key-light cosine's resource."""
        return self._written("albedo", self.albedo_target)

    @property
    def depth_channel(self) -> str:
        """The channel of `depth` that holds the linear depth: ``w`` when it is the RGBA32F
        ``normal`` (depth in w), else ``r``. Passed to shaders as ``DEPTH_CHANNEL``."""
        return "w" if self.depth == self.normal_target else "r"

    def extra(self, extra: GBufferExtra) -> str:
        """The resource of `extra`."""
        return self._written(extra.name, self.extras.get(extra.name))

    def has(self, extra: GBufferExtra) -> bool:
        """Whether the pass wrote `extra` (an optional input: the motion vectors, the glTF
        surface)."""
        return extra.name in self.extras

    def by_name(self) -> dict[str, str]:
        """Every target written, by export name (``zbuffer``, ``depth``, ``normal``, ``albedo``,
        the extras'): the frame's buffers start from these."""
        fixed = {"zbuffer": self.zbuffer, "depth": self.depth_target,
                 "normal": self.normal_target, "albedo": self.albedo_target}
        return {**{k: v for k, v in fixed.items() if v is not None}, **self.extras}

    def _written(self, name: str, resource: str | None) -> str:
        if resource is None:
            raise MissingTargetError(f"the G-buffer has no '{name}' (written: "
                                     f"{', '.join(self.by_name())}): ask for it in the "
                                     "effect's gbuffer_inputs or gbuffer_extras")
        return resource


class GBufferPass(Effect):
    """Draws the scene's batches into the G-buffer targets."""

    name = "gbuffer"
    label = "G-buffer"

    def add(self, frame: Frame, inputs: Collection[GBufferInput],
            extras: Sequence[GBufferExtra] = (),
            light_dir: Any = (0.0, 0.0, 1.0), ao_normal_map: bool = False) -> GBuffer:
        """Add the G-buffer pass writing what `inputs` (names of `INPUTS`) and `extras` ask;
        what it made (``depth`` may be the ``normal`` resource, see `GBuffer.depth_channel`).
        `light_dir`: the key light (view space, unit) whose cosine the ``albedo`` target
        holds; `ao_normal_map`: the ``normal`` target holds the normal-mapped normal instead of
        the geometric one."""
        unknown = set(inputs) - set(INPUTS)
        if unknown:
            raise ValueError(f"unknown G-buffer inputs {sorted(unknown)} (known: {INPUTS})")
        writes: dict[str, TextureDesc] = {}
        defines: dict[str, Any] = {}

        def output(resource: str, desc: TextureDesc) -> str:
            """Write `resource` at the next output location (the colour attachments are in
            the order of `writes`): the shader's WRITE_<NAME> and <NAME>_LOCATION."""
            defines[f"WRITE_{resource.upper()}"] = 1
            defines[f"{resource.upper()}_LOCATION"] = len(writes)
            writes[resource] = desc
            return resource

        normal = depth = albedo = None
        if "normal_depth" in inputs:
            normal = depth = output("normal", NORMAL_DEPTH)
        else:
            if "normal" in inputs:
                normal = output("normal", NORMAL)
            if "depth" in inputs:
                depth = output("depth", DEPTH)
        if "albedo" in inputs:
            albedo = output("albedo", ALBEDO)
        written: dict[str, str] = {}
        for extra in extras:
            if extra.name in written or extra.name in INPUTS:
                raise ValueError(f"G-buffer extra '{extra.name}' asked twice or shadows a "
                                 "fixed target")
            defines.update(extra.defines)
            written[extra.name] = output(extra.name, extra.desc)
        if ao_normal_map:
            defines["AO_NORMAL_MAP"] = 1
        writes["zbuffer"] = ZBUFFER
        program = self.program("gbuffer.frag", vertex="gbuffer.vert", **defines)
        scene = frame.scene
        light = tuple(float(c) for c in light_dir)

        def program_for(variant: MaterialVariant) -> Any:
            """The variant for a batch's material (texture, normal map, alpha mask, mirrored
            repeat): plain materials get the plain program, cached by the shader library."""
            prog = program if variant == PLAIN else self.program(
                "gbuffer.frag", vertex="gbuffer.vert", **defines, **variant.defines())
            if "u_light_dir" in prog:
                prog["u_light_dir"] = light
            return prog

        def run(pc: PassContext) -> None:
            pc.framebuffer.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            pc.ctx.enable_only(pc.ctx.DEPTH_TEST)
            if scene is not None:
                scene.draw(program_for, "u_base_color")

        self.add_pass(frame, "gbuffer", writes=dict(writes), run=run, program=program)
        return GBuffer("zbuffer", depth, normal, albedo, written)
