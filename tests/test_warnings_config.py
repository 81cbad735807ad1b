"""Tests that can fail on a warning (issue 27 item 7): pytest turns every warning into an error
except the ones pyproject.toml names, and the CLI tests' subprocesses get the same list
(tests/cli_env.py), with no blanket ``PYTHONWARNINGS=ignore`` anywhere in the tests."""

from __future__ import annotations

import tomllib
import warnings
from pathlib import Path

import pytest
from cli_env import ACCEPTED, pythonwarnings

ROOT = Path(__file__).resolve().parent.parent


def test_pytest_and_the_cli_tests_accept_the_same_warnings():
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert conf["filterwarnings"][0] == "error"
    assert conf["filterwarnings"][1:] == [f"{a}:{m}:{c}" for a, m, c in ACCEPTED]
    assert pythonwarnings().split(",")[0] == "error"


def test_a_warning_fails_a_test():
    with pytest.raises(UserWarning, match="an unnamed warning"):
        warnings.warn("an unnamed warning", UserWarning, stacklevel=1)


def test_no_test_hides_the_clis_warnings():
    blanket = ("PYTHONWARNINGS=" + '"ignore"', "PYTHONWARNINGS=" + "'ignore'")
    hits = [p.name for p in (ROOT / "tests").glob("*.py")
            if any(b in p.read_text() for b in blanket)]
    assert hits == []
