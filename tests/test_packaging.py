"""The wheel's package list (pyproject.toml) names every Python package of the repository.

setuptools installs only the packages listed; a sub-package missing from the list is left out
of the wheel, and `kurv` then fails on import after a non-editable install (as
tools/commands/ did when it was made). The editable install the tests run under cannot see that.
"""

from __future__ import annotations

import tomllib

from paths import REPO

NOT_INSTALLED = {"tests", "benchmarks", ".venv", "build"}  # the repository's own tools


def test_every_package_of_the_repository_is_in_the_wheel():
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"])
    found = set()
    for init in REPO.rglob("__init__.py"):
        parts = init.parent.relative_to(REPO).parts
        if parts and (parts[0] in NOT_INSTALLED or parts[0].startswith(".")):
            continue
        found.add(".".join(("kurv", *parts)))
    assert found == listed
