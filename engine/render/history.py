"""History resources: textures that live from one frame to the next (temporal effects).

A frame's recipe declares a history resource with the graph (`RenderGraph.add_history`): a
name and a `TextureDesc` like any transient texture. One pass writes it in the frame; the next
frame's passes read what it wrote under the name `previous(name)` (``<name>@prev``). The
`HistoryStore` behind it (one per renderer, like the texture pool) keeps two textures per
history and swaps them at the end of each frame, so the write target of frame n is the read
source of frame n + 1, with no copy.

What was written is *valid* for the next frame only if nothing broke the chain:

  * a reset (`reset`: a camera cut, a new scene, the demo's "reset history"),
  * a different pixel size or descriptor (a resize: the textures are made again),
  * a frame in which no live pass wrote it (the effect was switched off, or culled).

A pass reading a history learns whether its contents are valid from
``PassContext.history_valid``; it must treat invalid contents as absent (a temporal filter then
takes the current frame alone). Textures of a history no frame wrote for `max_idle_frames`
frames are freed; `clear` frees them all. The store allocates through the pool's allocator and
drops the pool's cached framebuffers of a texture it frees (a freed texture's id may be reused).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from kurv.engine.render.resources import TextureDesc, TexturePool

PREVIOUS = "@prev"  # suffix of the resource name under which passes read last frame's contents


def previous(name: str) -> str:
    """The resource name of history `name`'s contents from the previous frame."""
    return name + PREVIOUS


@dataclass
class _History:
    desc: TextureDesc
    size: tuple[int, int]
    textures: list[Any]  # [read: last frame's, write: this frame's]
    valid: bool = False  # textures[0] holds what the previous frame wrote
    written: bool = False  # textures[1] was written in the frame being executed
    idle_frames: int = 0


class HistoryStore:
    """The textures of every history resource of one renderer (module docstring).

    Args:
        pool: the renderer's texture pool (its allocator makes the textures; its framebuffer
            cache is told when one is freed).
        max_idle_frames: free a history's textures after this many frames without a write.
    """

    def __init__(self, pool: TexturePool, max_idle_frames: int = 3):
        self.pool = pool
        self.max_idle_frames = max_idle_frames
        self._entries: dict[str, _History] = {}
        self.resets = 0  # how many times `reset` was called (the demo shows it)

    def _entry(self, name: str, desc: TextureDesc, size: tuple[int, int]) -> _History:
        entry = self._entries.get(name)
        if entry is not None and (entry.desc, entry.size) != (desc, tuple(size)):
            self._free(entry)  # a resize or another format: last frame's contents are gone
            entry = None
        if entry is None:
            alloc = self.pool.allocator
            size = (int(size[0]), int(size[1]))
            entry = _History(desc, size, [alloc.create_texture(desc, size) for _ in range(2)])
            self._entries[name] = entry
        return entry

    def read(self, name: str, desc: TextureDesc, size: tuple[int, int]) -> tuple[Any, bool]:
        """The texture holding `name`'s previous-frame contents, and whether they are valid."""
        entry = self._entry(name, desc, size)
        return entry.textures[0], entry.valid

    def write(self, name: str, desc: TextureDesc, size: tuple[int, int]) -> Any:
        """The texture this frame writes `name` into (next frame's `read`)."""
        entry = self._entry(name, desc, size)
        entry.written = True
        return entry.textures[1]

    def end_frame(self) -> None:
        """Swap what was written into the read slot; what was not written turns invalid."""
        for name, entry in list(self._entries.items()):
            if entry.written:
                entry.textures.reverse()
                entry.valid, entry.written, entry.idle_frames = True, False, 0
            else:
                entry.valid = False
                entry.idle_frames += 1
                if entry.idle_frames > self.max_idle_frames:
                    self._free(entry)
                    del self._entries[name]

    def reset(self) -> None:
        """Forget every history's contents (a camera cut, a new scene): the next frame's reads
        are invalid. The textures stay allocated."""
        for entry in self._entries.values():
            entry.valid = False
        self.resets += 1

    def valid(self, name: str) -> bool:
        """Whether history `name` holds a valid previous frame now."""
        entry = self._entries.get(name)
        return entry is not None and entry.valid

    def _free(self, entry: _History) -> None:
        for tex in entry.textures:
            self.pool.drop_framebuffers(tex)
            self.pool.allocator.free(tex)
        entry.textures = []

    def clear(self) -> None:
        """Free every history texture (on shutdown or context loss)."""
        for entry in self._entries.values():
            self._free(entry)
        self._entries.clear()

    @property
    def texture_count(self) -> int:
        """History textures allocated (two per history)."""
        return sum(len(e.textures) for e in self._entries.values())

    @property
    def allocated_bytes(self) -> int:
        """GPU memory of the history textures, in bytes."""
        return sum(len(e.textures) * e.desc.nbytes(e.size) for e in self._entries.values())
