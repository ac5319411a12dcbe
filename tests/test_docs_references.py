"""The README and docs/ point at things that exist: every relative link's file and heading
anchor, and every repository path named in the text (a glob must match a file).

The docs cite the code and the measurements by path (shaders/lib/area_horizon.glsl,
benchmarks/results/...), and cross-link their sections by heading; a renamed file or heading
would leave a reader at a dead end without any other test noticing."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from paths import REPO

PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
# A path of the repository named in prose or code spans: a top-level folder, then a name.
REPO_PATH = re.compile(r"(?<![\w/.-])((?:engine|effects|shaders|tools|benchmarks|tests|scenes|docs"
                       r"|\.ci)/[\w./*-]*[\w*])")
LINK = re.compile(r"\]\(([^)\s]+)\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
# Files that a page itself creates in its walk-through (docs/architecture.md's example effect).
WRITTEN_BY_THE_PAGE = {"shaders/neighbour_ao.frag"}


def _prose(text: str) -> str:
    """The page without its fenced code blocks (their '#' lines are not headings)."""
    return re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)


def github_anchor(heading: str) -> str:
    """The fragment GitHub gives a heading: lower case, punctuation (backticks, brackets, dots,
    commas...) dropped, each space a hyphen."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """Every heading's fragment on `page`; a repeated heading gets -1, -2, ... as on GitHub."""
    seen: dict[str, int] = {}
    found = set()
    for line in _prose(page.read_text()).splitlines():
        if m := HEADING.match(line):
            base = github_anchor(m.group(2))
            n = seen.get(base, 0)
            seen[base] = n + 1
            found.add(base if n == 0 else f"{base}-{n}")
    return found


def test_github_anchor_follows_githubs_rule():
    assert github_anchor("The area estimator (`scale = area`, the default)") == (
        "the-area-estimator-scale--area-the-default")
    assert github_anchor("Against the targets of issue 19 (the check set)") == (
        "against-the-targets-of-issue-19-the-check-set")
    assert github_anchor("ꟻLIP and SSIM") == "ꟻlip-and-ssim"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_relative_link_reaches_a_file_and_heading(page):
    broken = []
    for target in LINK.findall(_prose(page.read_text())):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):  # https:, mailto:
            continue
        path, _, fragment = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            broken.append(f"{target} (no such file)")
        elif fragment and dest.suffix == ".md" and fragment not in anchors(dest):
            broken.append(f"{target} (no such heading)")
    assert not broken, f"{page.name}: {broken}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_repository_path_named_exists(page):
    missing = []
    for name in REPO_PATH.findall(page.read_text()):
        name = name.rstrip(".")
        if name in WRITTEN_BY_THE_PAGE:
            continue
        if not (any(REPO.glob(name)) if "*" in name else (REPO / name).exists()):
            missing.append(name)
    assert not missing, f"{page.name} names paths that do not exist: {sorted(set(missing))}"
