"""docs/gltf-support.md is true: every test its core table names exists, and every extension
row does what it says on a file that uses (and one that requires) the extension."""

from __future__ import annotations

import re

import pytest
from gltf_builder import GltfBuilder
from paths import REPO

from kurv.engine.errors import SceneError
from kurv.engine.scene.gltf_container import IMPLEMENTED_EXTENSIONS
from kurv.engine.scene.gltf_model import read_gltf

DOC = REPO / "docs" / "gltf-support.md"
STATUSES = {"supported", "partial", "read", "ignored", "refused"}


def _table(heading: str) -> list[list[str]]:
    """The rows (cells stripped) of the table under `heading`."""
    text = DOC.read_text()
    section = text.split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("|")]
    return [[c.strip() for c in row.strip("|").split("|")] for row in rows[2:]]


def _test_names() -> set[str]:
    names = set()
    for path in (REPO / "tests").glob("test_*.py"):
        names.update(re.findall(r"^def (test_\w+)", path.read_text(), re.MULTILINE))
    return names


def test_every_core_row_has_a_status_and_its_test_exists():
    rows = _table("Core features")
    assert len(rows) >= 45
    names = _test_names()
    for feature, status, _told, checked in rows:
        assert status in STATUSES, feature
        if status in ("ignored", "partial", "refused") and not _told:
            pytest.fail(f"{feature}: an {status} feature must say how the user is told")
        if checked:
            assert checked in names, f"{feature}: no test named {checked}"


def _triangle(extension: str, required: bool) -> GltfBuilder:
    b = GltfBuilder()
    b.scene(b.node(mesh=b.mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]])))
    b.doc["extensionsUsed"] = [extension]
    if required:
        b.doc["extensionsRequired"] = [extension]
    return b


@pytest.mark.parametrize("row", _table("Extensions"), ids=lambda r: r[0])
def test_every_extension_row_is_true(tmp_path, row):
    extension, status, told = row
    if extension == "any other extension":
        extension = "EXT_not_a_real_extension"
    assert status in ("supported", "ignored"), extension
    assert (status == "supported") == (extension in IMPLEMENTED_EXTENSIONS), extension
    used = read_gltf(_triangle(extension, False).write_gltf(tmp_path / "used.gltf"))
    warned = [w for w in used.warnings if extension in w]
    if status == "supported":
        assert not warned
        read_gltf(_triangle(extension, True).write_gltf(tmp_path / "required.gltf"))
    else:
        assert warned == [f"ignoring the glTF extension {extension} (not implemented)"]
        assert told.startswith("one warning")
        with pytest.raises(SceneError, match=f"requires the glTF extension {extension}"):
            read_gltf(_triangle(extension, True).write_gltf(tmp_path / "required.gltf"))


def test_the_limits_table_lists_every_limit_with_its_value():
    from kurv.engine.scene import gltf_limits

    rows = {r[0].strip("`"): r[1] for r in _table("Limits")}
    limits = {k: v for k, v in vars(gltf_limits).items() if k.startswith("MAX_")}
    assert set(rows) == set(limits)
    for name, value in limits.items():
        assert rows[name] == f"{value:,}", name
