"""The architecture, checked: layers point one way (tools -> effects -> engine), so do engine/'s
sub-packages (reference -> profiling -> render -> scene -> its top-level modules), there are no
import cycles (function-level imports included), the engine names no effect, and `kurv --help`
loads no GL, numpy or model-loading code."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

from paths import REPO

from kurv.effects import registry

LAYERS = ("engine", "effects", "tools")  # each may import only those before it
# engine/'s parts, each importing only those before it: its top-level modules (errors, params,
# config, output: no GL), the scene (models, loading, cameras, scene files: no GL), rendering
# (GL, the graph, the scene's upload), GPU profiling (timers, their calibration), the
# ray-traced reference.
ENGINE_PARTS = ("", "scene", "render", "profiling", "reference")


def _modules() -> dict[str, Path]:
    """Every module of the package: dotted name (kurv.engine.params) -> file."""
    out = {}
    for layer in LAYERS:
        for path in sorted((REPO / layer).rglob("*.py")):
            parts = path.relative_to(REPO).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(("kurv", *parts))] = path
    return out


def _imports(path: Path, top_level_only: bool, type_checking: bool = False) -> set[str]:
    """The kurv modules a file imports: all of them, or only those run at import time; those
    under ``if TYPE_CHECKING`` (annotations only) when `type_checking`."""
    tree = ast.parse(path.read_text())
    found = set()
    skipped = set()
    if not type_checking:
        for node in ast.walk(tree):
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                skipped.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    nodes = tree.body if top_level_only else ast.walk(tree)
    for node in nodes:
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("kurv"))
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("kurv"):
            found.add(node.module)
    return found


def test_layers_point_one_way():
    for module, path in _modules().items():
        layer = LAYERS.index(module.split(".")[1])
        for imported in _imports(path, top_level_only=False, type_checking=True):
            parts = imported.split(".")
            if len(parts) > 1 and parts[1] in LAYERS:
                assert LAYERS.index(parts[1]) <= layer, f"{module} imports {imported}"


def _engine_part(module: str) -> int:
    """The index in `ENGINE_PARTS` of an engine module (kurv.engine.render.graph -> render)."""
    parts = module.split(".")
    return ENGINE_PARTS.index(parts[2] if len(parts) > 3 else "")


def test_engine_parts_point_one_way():
    for module, path in _modules().items():
        if not module.startswith("kurv.engine."):
            continue
        for imported in _imports(path, top_level_only=False, type_checking=True):
            if imported.startswith("kurv.engine.") or imported == "kurv.engine":
                assert _engine_part(imported) <= _engine_part(module), \
                    f"{module} imports {imported}"


def test_no_import_cycles():
    # Function-level imports count too: a cycle through them works only by the order of calls.
    modules = _modules()
    graph = {m: {i for i in _imports(p, top_level_only=False) if i in modules}
             for m, p in modules.items()}
    state: dict[str, int] = {}  # 1: on the stack, 2: done

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for n in graph[m]:
            assert state.get(n) != 1, "import cycle: " + " -> ".join([*stack, m, n])
            if n not in state:
                visit(n, [*stack, m])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [])


def test_the_engine_names_no_effect():
    names = set(registry())
    assert {"none", "curvature_ao", "ssao", "hbao", "gbuffer", "composite"} <= names
    for path in sorted((REPO / "engine").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                assert node.value not in names, f"{path.relative_to(REPO)} names '{node.value}'"


def test_help_loads_no_heavy_module():
    # `kurv --help` builds the parser from the command table alone; `kurv render --help`
    # imports the effects' declarations but no model loading, ray tracing or plotting.
    code = ("import sys\nfrom kurv.tools.cli import build_parser\n"
            "build_parser({argv})\n"
            "print(' '.join(m for m in ('moderngl', 'numpy', 'trimesh', 'scipy', 'embreex',"
            " 'matplotlib', 'skimage', 'PIL') if m in sys.modules))")
    bare = subprocess.run([sys.executable, "-c", code.format(argv="[]")], capture_output=True,
                          text=True, check=True).stdout.split()
    assert bare == []
    for command in ("render", "profile", "compare", "params", "demo"):
        loaded = subprocess.run([sys.executable, "-c", code.format(argv=[command])],
                                capture_output=True, text=True, check=True).stdout.split()
        assert not {"trimesh", "scipy", "embreex", "matplotlib", "skimage"} & set(loaded), \
            (command, loaded)


def test_the_readme_lists_every_module():
    readme = (REPO / "README.md").read_text()
    table = readme[readme.index("| module | job |"):readme.index("| folder | contents |")]
    for module, path in _modules().items():
        if path.name == "__init__.py" and path.parent.name in LAYERS:
            continue  # the layers' own docstrings
        # A cell names a module as `render/context.py` or, after the first, `shaders.py`.
        assert re.search(rf"[`/]{re.escape(path.name)}`", table), f"README misses {module}"
