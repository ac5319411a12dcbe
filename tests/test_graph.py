"""Render graph validation, culling, lifetimes, pool reuse and resize, without GL."""

from __future__ import annotations

import pytest

from kurv.engine.render.graph import GraphError, RenderGraph
from kurv.engine.render.history import HistoryStore, previous
from kurv.engine.render.resources import TextureDesc, TexturePool

RGBA8 = TextureDesc(4, "f1")
R16F = TextureDesc(1, "f2")
HALF = TextureDesc(1, "f2", scale=0.5)


class FakeTexture:
    def __init__(self, desc, size, serial):
        self.desc, self.size, self.serial = desc, size, serial
        self.released = False

    def use(self, unit):
        pass

    def release(self):
        self.released = True


class FakeFramebuffer:
    def __init__(self, colors, depth):
        self.colors, self.depth = colors, depth
        self.released = False

    def use(self):
        pass

    def release(self):
        self.released = True


class FakeAllocator:
    def __init__(self):
        self.created: list[FakeTexture] = []
        self.freed: list = []

    def create_texture(self, desc, size):
        tex = FakeTexture(desc, size, len(self.created))
        self.created.append(tex)
        return tex

    def create_framebuffer(self, colors, depth):
        return FakeFramebuffer(colors, depth)

    def free(self, obj):
        self.freed.append(obj)


class FakeProgram(dict):
    """Stands in for a moderngl program: `in` and item assignment."""


def _frame(size=(64, 48), log=None):
    log = log if log is not None else []
    g = RenderGraph(size)
    g.import_target("screen", FakeFramebuffer([], None), size)

    def rec(name):
        return lambda pc: log.append((name, pc.size))

    g.add_pass("gbuffer", writes={"depth": R16F, "normal": RGBA8}, run=rec("gbuffer"))
    g.add_pass("ssao", reads={"u_depth": "depth", "u_normal": "normal"},
               writes={"ao_raw": HALF}, run=rec("ssao"), program=FakeProgram(u_depth=0))
    g.add_pass("unused", reads={"u_depth": "depth"}, writes={"junk": RGBA8},
               run=rec("unused"), program=FakeProgram())
    g.add_pass("blur", reads={"u_ao": "ao_raw"}, writes={"ao": R16F}, run=rec("blur"),
               program=FakeProgram())
    g.add_pass("composite", reads={"u_ao": "ao", "u_normal": "normal"},
               writes={"screen": None}, run=rec("composite"), program=FakeProgram())
    return g, log


def test_reads_need_an_earlier_writer():
    g = RenderGraph((8, 8))
    with pytest.raises(GraphError, match="reads 'depth', which no earlier pass writes"):
        g.add_pass("ssao", reads={"u_depth": "depth"}, writes={"ao": R16F},
                   run=lambda pc: None, program=FakeProgram())


def test_one_writer_per_transient_resource():
    g = RenderGraph((8, 8))
    g.add_pass("a", writes={"x": R16F}, run=lambda pc: None)
    with pytest.raises(GraphError, match="written by both 'a' and 'b'"):
        g.add_pass("b", writes={"x": R16F}, run=lambda pc: None)


def test_imported_targets_take_several_writers_in_order():
    log = []
    g, log = _frame(log=log)
    g.add_pass("ui", writes={"screen": None}, run=lambda pc: log.append(("ui",)))
    g.execute(None, TexturePool(FakeAllocator()))
    assert [entry[0] for entry in log][-2:] == ["composite", "ui"]


def test_culling_drops_passes_nobody_reads():
    g, log = _frame()
    compiled = g.compile()
    assert [p.name for p in compiled.live] == ["gbuffer", "ssao", "blur", "composite"]
    assert [p.name for p in compiled.culled] == ["unused"]
    g.execute(None, TexturePool(FakeAllocator()))
    assert [entry[0] for entry in log] == ["gbuffer", "ssao", "blur", "composite"]
    assert "culled: unused" in g.describe()


def test_export_keeps_a_pass_alive_and_its_texture_readable():
    g, _ = _frame()
    g.export("junk")
    assert "unused" in [p.name for p in g.compile().live]
    textures = g.execute(None, TexturePool(FakeAllocator()))
    assert set(textures) == {"junk"}


def test_descriptors_resolve_against_the_frame_size():
    g, log = _frame(size=(64, 48))
    g.execute(None, TexturePool(FakeAllocator()))
    sizes = dict(log)
    assert sizes["gbuffer"] == (64, 48)
    assert sizes["ssao"] == (32, 24)  # scale 0.5
    assert HALF.resolve((3, 1)) == (2, 1)  # never below one pixel


def test_pool_reuses_textures_after_their_last_use():
    alloc = FakeAllocator()
    g, _ = _frame()
    g.execute(None, TexturePool(alloc))
    # depth and normal (gbuffer), ao_raw (half size). `ao` has the descriptor of `depth`,
    # whose last use (ssao) is over when blur runs, so it reuses that texture.
    assert len(alloc.created) == 3
    assert g.compile().last_use["depth"] == 1


def test_pool_reuses_across_frames_and_evicts_idle_textures():
    alloc = FakeAllocator()
    pool = TexturePool(alloc, max_idle_frames=3)
    for _ in range(5):
        g, _ = _frame(size=(64, 48))
        g.execute(None, pool)
        pool.end_frame()
    assert len(alloc.created) == 3  # steady state: no new allocations
    for _ in range(2):
        g, _ = _frame(size=(80, 60))  # resize
        g.execute(None, pool)
        pool.end_frame()
    assert len(alloc.created) == 6
    assert not any(t in alloc.freed for t in alloc.created[:3])  # still within the idle window
    for _ in range(2):
        g, _ = _frame(size=(80, 60))
        g.execute(None, pool)
        pool.end_frame()
    assert all(t in alloc.freed for t in alloc.created[:3])  # the old size is gone
    assert pool.texture_count == 3


def test_framebuffers_are_cached_per_attachment_set():
    alloc = FakeAllocator()
    pool = TexturePool(alloc)
    a, b = alloc.create_texture(RGBA8, (4, 4)), alloc.create_texture(RGBA8, (4, 4))
    assert pool.framebuffer([a]) is pool.framebuffer([a])
    assert pool.framebuffer([a]) is not pool.framebuffer([a, b])


def test_texture_memory_is_counted():
    assert TextureDesc(4, "f2").nbytes((10, 10)) == 800
    assert TextureDesc(depth=True).nbytes((10, 10)) == 400
    pool = TexturePool(FakeAllocator())
    pool.acquire(RGBA8, (16, 16))
    assert pool.allocated_bytes == 1024


def test_to_dot_lists_passes_and_resources():
    g, _ = _frame()
    dot = g.to_dot()
    assert '"gbuffer" -> "depth";' in dot and '"unused" [shape=box, style=dashed];' in dot


def test_depth_test_attaches_a_depth_texture_read_only():
    zbuffer = TextureDesc(depth=True)
    g = RenderGraph((8, 8))
    g.add_pass("gbuffer", writes={"depth": R16F, "zbuffer": zbuffer}, run=lambda pc: None)
    with pytest.raises(GraphError, match="depth-tests against 'depth', which no earlier pass"):
        g.add_pass("bad", writes={"x": R16F}, run=lambda pc: None, depth_test="depth")
    seen = []
    g.add_pass("ao", reads={"u_depth": "depth"}, writes={"ao_raw": R16F}, depth_test="zbuffer",
               run=lambda pc: seen.append(pc.framebuffer), program=FakeProgram())
    g.export("ao_raw")
    compiled = g.compile()
    assert compiled.last_use["zbuffer"] == 1  # a read: kept alive until the pass has run
    g.execute(None, TexturePool(FakeAllocator()))
    (fbo,) = seen
    assert fbo.depth is not None and fbo.depth.desc == zbuffer and fbo.depth_mask is False
    assert "(depth test: zbuffer)" in g.describe()
    assert '"zbuffer" -> "ao"' in g.to_dot()


# -- history resources (engine/render/history.py) ---------------------------------------------

def test_a_history_is_written_in_one_frame_and_read_in_the_next():
    alloc = FakeAllocator()
    pool = TexturePool(alloc)
    store = HistoryStore(pool)
    desc = TextureDesc(1, "f2")
    seen = []

    def frame(size):
        graph = RenderGraph(size)
        prev = graph.add_history("acc", desc)
        graph.import_target("screen", FakeFramebuffer([], None), size)
        graph.add_pass("make", writes={"x": desc}, run=lambda pc: None)
        graph.add_pass("accumulate", reads={"u_x": "x", "u_prev": prev}, writes={"acc": desc},
                       run=lambda pc: seen.append((store.read("acc", desc, size)[0],
                                                   pc.history_valid)),
                       program=FakeProgram())
        graph.add_pass("show", reads={"u": "acc"}, writes={"screen": None},
                       run=lambda pc: None, program=FakeProgram())
        graph.execute(None, pool, history=store)
        store.end_frame()
        pool.end_frame()
        return graph

    frame((8, 8))
    frame((8, 8))
    frame((8, 8))
    assert [v for _, v in seen] == [{"acc": False}, {"acc": True}, {"acc": True}]
    assert seen[0][0] is not seen[1][0] and seen[0][0] is seen[2][0]  # ping-pong, no copy
    store.reset()  # a camera cut
    frame((8, 8))
    assert seen[-1][1] == {"acc": False}
    frame((8, 8))
    assert seen[-1][1] == {"acc": True}
    frame((16, 8))  # a resize: made again, invalid
    assert seen[-1][1] == {"acc": False}
    assert store.texture_count == 2
    for _ in range(5):  # frames that never write it: freed after the idle frames
        store.end_frame()
    assert store.texture_count == 0
    store.clear()
    pool.clear()
    freed = [o for o in alloc.freed if isinstance(o, FakeTexture)]
    assert len(freed) == len(set(map(id, freed))) == len(alloc.created)  # each once


def test_the_graph_refuses_a_history_written_with_another_format():
    graph = RenderGraph((4, 4))
    graph.add_history("acc", TextureDesc(1, "f2"))
    with pytest.raises(GraphError, match="another descriptor"):
        graph.add_pass("p", writes={"acc": TextureDesc(2, "f2")}, run=lambda pc: None)
    assert previous("acc") == "acc@prev"
