"""No silent fallbacks (issue 27 item 4; vmsctl/fallbacks.py): the fused path's fall-back to
the Python reference and the numba cache loader's fall-backs are named warnings of the run,
and the project has no ``except Exception: pass``."""

from __future__ import annotations

import re
from pathlib import Path

from benchmarks import run as brun
from benchmarks.tune.study import compose_experiment
from vmsctl import fallbacks

ROOT = Path(__file__).resolve().parent.parent


def _experiment(*over: str):
    return brun.build_experiment(compose_experiment(
        ["quiet=true", "scenario=short", "scenario.duration=0.6", "scenario.transient=0.3",
         *over]))


def test_no_blanket_except_pass_in_the_project():
    pattern = re.compile(r"except\s+(Exception|BaseException)?\s*(as \w+)?:\s*(#[^\n]*)?\n"
                         r"\s*pass\b")
    hits = [f"{p.relative_to(ROOT)}" for d in ("vmsctl", "benchmarks", "hydra_plugins", "tests")
            for p in (ROOT / d).rglob("*.py") if pattern.search(p.read_text())]
    assert hits == []


def test_a_failing_fused_path_is_a_named_warning(monkeypatch):
    from vmsctl.control.controller import HierarchicalController
    from vmsctl.control.laws.baselines.controller import shadow_fast_path

    exp = _experiment("controller=osc")
    ctl = exp.controller

    def broken(self):
        raise TypeError("fused path changed its interface")

    monkeypatch.setattr(HierarchicalController, "_fast_path", broken)
    assert shadow_fast_path(ctl) is None  # the Python reference runs instead
    line = ("fallback: fused path: controller=osc evaluates in Python (the reference path) "
            "instead of the fused compiled kernel (TypeError: fused path changed its interface)")
    assert line in fallbacks.since(0)


def test_a_run_reports_the_fallbacks_since_its_build():
    exp = _experiment("controller=standard")
    line = fallbacks.record("test", "a path taken instead", ValueError("why"))
    later = _experiment("controller=standard")
    r = exp.run()
    assert line in r.metrics["warnings"]
    assert line not in later.run().metrics["warnings"]  # built after it: not its fallback


def test_a_normal_run_has_no_fallback():
    """The light numba cache load works on this install: a fresh process runs a job without
    any ``fallback`` warning (a drift of numba's internals would name one here)."""
    import json
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", (
        "import json\nfrom benchmarks import run as brun\n"
        "from benchmarks.tune.study import compose_experiment\n"
        "c = compose_experiment(['quiet=true', 'scenario=short', 'scenario.duration=0.6', "
        "'scenario.transient=0.3'])\n"
        "print(json.dumps(brun.build_experiment(c).run().metrics['warnings']))\n")],
        cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    warnings = json.loads(r.stdout.strip().splitlines()[-1])
    assert not [w for w in warnings if w.startswith("fallback")], warnings
    assert "vmsctl: warning: fallback" not in r.stderr

