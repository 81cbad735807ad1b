"""pyproject.toml pins every dependency to the major versions tested (issue 25): each has an
upper bound, numba and llvmlite to one minor release, and the installed versions satisfy it."""

from __future__ import annotations

import tomllib
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.version import Version

ROOT = Path(__file__).resolve().parent.parent
DEPS = [Requirement(r) for r in
        tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]]


@pytest.mark.parametrize("req", DEPS, ids=[r.name for r in DEPS])
def test_each_dependency_has_an_upper_bound_the_installed_version_meets(req):
    assert any(s.operator in ("<", "<=", "~=", "==") for s in req.specifier), str(req)
    try:
        installed = version(req.name)
    except PackageNotFoundError:
        pytest.skip(f"{req.name} not installed here")
    assert req.specifier.contains(installed, prereleases=True), (str(req), installed)


def test_numba_and_llvmlite_are_pinned_to_a_tested_minor_release():
    pins = {r.name: r.specifier for r in DEPS}
    assert pins["hydra-core"].contains("1.3.8") and not pins["hydra-core"].contains("1.4.0")
    for name in ("numba", "llvmlite"):
        low = next(Version(s.version) for s in pins[name] if s.operator == ">=")
        high = next(Version(s.version) for s in pins[name] if s.operator == "<")
        assert high == Version(f"{low.major}.{low.minor + 1}"), (name, low, high)
