"""User laws at every entry point (issue 29.3): a small law package, built here as a wheel and
installed with pip into a folder of this test (``pip install --target``, put on PYTHONPATH;
removed with tmp_path), declares the entry point group ``vmsctl.laws``; its
second module registers a law on import (``+controller.module=...``). Both laws run through
``benchmarks.run``, ``benchmarks.doctor``, ``benchmarks.tune.study`` and :func:`vmsctl.run`; an
unknown law's error says how to register one."""

from __future__ import annotations

import base64
import hashlib
import json
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
from cli_env import pythonwarnings

ROOT = Path(__file__).resolve().parent.parent
TINY = ["scenario.duration=0.3", "scenario.transient=0.1"]

ENTRY_POINTS = """\
[vmsctl.laws]
tanh_ep = vmsctl_testlaws.laws:TanhEntryPointLaw
"""

LAWS = '''\
"""(13) minus K_s tanh(s / eps), declared as an entry point (registered by vmsctl)."""
import numpy as np

from vmsctl import HierarchicalLaw


class TanhEntryPointLaw(HierarchicalLaw):
    name = "tanh_ep"
    equation = "(13) - K_s tanh(s/eps)"

    def sliding_term(self, s):
        return np.tanh(np.asarray(s) / self.eps)
'''

MORE = '''\
"""A module that registers its law on import (+controller.module=vmsctl_testlaws.more)."""
import numpy as np

from vmsctl import HierarchicalLaw, register_law


@register_law
class CubicLaw(HierarchicalLaw):
    name = "cubic_mod"
    config_base = "smc"  # controller=cubic_mod takes smc's gain sets

    def sliding_term(self, s):
        return np.clip(np.asarray(s) / self.eps, -1, 1) ** 3
'''


def _wheel(path: Path, files: dict[str, str]) -> Path:
    """A pure-Python wheel (PEP 427) of ``files`` (archive name -> text), with its RECORD:
    what a build backend would make, without needing one (CI's fresh venv has only pip)."""
    dist = "vmsctl_testlaws-0.0.1.dist-info"
    files = {**files,
             f"{dist}/METADATA": "Metadata-Version: 2.1\nName: vmsctl-testlaws\n"
                                 "Version: 0.0.1\n",
             f"{dist}/WHEEL": "Wheel-Version: 1.0\nGenerator: vmsctl-tests\n"
                              "Root-Is-Purelib: true\nTag: py3-none-any\n",
             f"{dist}/entry_points.txt": ENTRY_POINTS}
    record = []
    whl = path / "vmsctl_testlaws-0.0.1-py3-none-any.whl"
    with zipfile.ZipFile(whl, "w") as z:
        for name, text in files.items():
            data = text.encode()
            digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=")
            record.append(f"{name},sha256={digest.decode()},{len(data)}")
            z.writestr(name, data)
        z.writestr(f"{dist}/RECORD", "\n".join([*record, f"{dist}/RECORD,,"]) + "\n")
    return whl


@pytest.fixture(scope="module")
def law_pkg(tmp_path_factory):
    """The folder the law package is installed into by pip (for PYTHONPATH / sys.path)."""
    whl = _wheel(tmp_path_factory.mktemp("lawpkg_wheel"),
                 {"vmsctl_testlaws/__init__.py": "", "vmsctl_testlaws/laws.py": LAWS,
                  "vmsctl_testlaws/more.py": MORE})
    target = tmp_path_factory.mktemp("lawpkg_site")
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                        "--no-index", "--target", str(target), str(whl)],
                       capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (target / "vmsctl_testlaws-0.0.1.dist-info" / "entry_points.txt").is_file()
    return target


def _run(args, law_pkg, timeout=240):
    env = dict(os.environ, PYTHONWARNINGS=pythonwarnings(), MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([str(law_pkg), str(ROOT)]))
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=timeout)


def _metrics(d: Path) -> dict:
    return json.loads((d / "metrics.json").read_text())


def test_entry_point_law_runs_through_benchmarks_run(law_pkg, tmp_path):
    r = _run(["-m", "benchmarks.run", "controller=tanh_ep", *TINY, f"hydra.run.dir={tmp_path}"],
             law_pkg)
    assert r.returncode == 0, r.stderr[-2000:]
    m = _metrics(tmp_path)
    assert m["controller"] == "tanh_ep" and m["status"] == "ok"
    assert m["provenance"]["config"]["controller"]["kp"] == 3.0  # csma's gain set (config_base)
    assert 0 < m["pos_mean_cm"] < 50


def test_module_law_runs_through_benchmarks_run_and_a_joblib_sweep(law_pkg, tmp_path):
    r = _run(["-m", "benchmarks.run", "-m", "hydra/launcher=joblib", "controller=cubic_mod,csma",
              "+controller.module=vmsctl_testlaws.more", *TINY, f"hydra.sweep.dir={tmp_path}"],
             law_pkg)
    assert r.returncode == 0, r.stderr[-2000:]
    got = {(m := _metrics(tmp_path / str(i)))["controller"]: m for i in (0, 1)}
    assert set(got) == {"cubic_mod", "csma"} and all(m["status"] == "ok" for m in got.values())
    cfg = got["cubic_mod"]["provenance"]["config"]["controller"]
    assert cfg["module"] == "vmsctl_testlaws.more"
    assert cfg["gain_sets"]["tuned_aiauv"]["kd"] == 14.93  # smc's set (config_base), not csma's
    assert got["cubic_mod"]["pos_mean_cm"] != got["csma"]["pos_mean_cm"]


def test_user_laws_through_doctor_and_tune(law_pkg, tmp_path):
    r = _run(["-m", "benchmarks.doctor", "controller=tanh_ep", *TINY], law_pkg)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "findings" in r.stdout
    r = _run(["-m", "benchmarks.tune", "controller=cubic_mod",
              "+controller.module=vmsctl_testlaws.more", *TINY, "tune.n_trials=2",
              "tune.space.kp=[1,10]", "tune.space.ks=[1,10]",
              f"tune.dir={tmp_path / 'study'}"], law_pkg)
    assert r.returncode == 0, r.stdout[-1500:] + r.stderr[-2000:]
    trials = (tmp_path / "study" / "trials.csv").read_text().splitlines()
    assert len(trials) >= 3  # header + 2 trials
    assert (tmp_path / "study" / "best.yaml").is_file()


def test_unknown_law_says_how_to_register_one(law_pkg, tmp_path):
    r = _run(["-m", "benchmarks.run", "controller=nosuch_law", *TINY,
              f"hydra.run.dir={tmp_path}"], law_pkg)
    assert r.returncode == 2
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("vmsctl: error: ConfigError: controller=nosuch_law is invalid")
    assert "+controller.module=MODULE" in line and "'vmsctl.laws'" in line
    r = _run(["-m", "benchmarks.run", "+controller.module=vmsctl_testlaws.nosuch", *TINY,
              f"hydra.run.dir={tmp_path}"], law_pkg)
    assert r.returncode == 2
    assert "ConfigError: controller.module='vmsctl_testlaws.nosuch' is invalid" in r.stderr


def test_user_laws_through_vmsctl_run(law_pkg, monkeypatch):
    import vmsctl

    monkeypatch.syspath_prepend(str(law_pkg))
    r = vmsctl.run("controller=tanh_ep", *TINY)
    assert r.metrics["controller"] == "tanh_ep" and r.status == "ok"
    r2 = vmsctl.run("controller=cubic_mod", "+controller.module=vmsctl_testlaws.more", *TINY)
    assert r2.metrics["controller"] == "cubic_mod" and r2.status == "ok"
    assert r2.config.controller.module == "vmsctl_testlaws.more"
    with pytest.raises(vmsctl.ConfigError, match=r"\+controller\.module=MODULE") as e:
        vmsctl.run("controller.name=nosuch_law", *TINY)
    assert e.value.key == "controller.name"


def test_a_broken_entry_point_warns_and_the_others_load(tmp_path, capsys, monkeypatch):
    """A package whose entry point does not import is reported (stderr, entry_point_errors),
    never silently dropped."""
    from vmsctl.jobs import user_laws

    dist = tmp_path / "broken_laws-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-laws\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(textwrap.dedent("""\
        [vmsctl.laws]
        broken = broken_laws_nowhere:Law
        """))
    monkeypatch.syspath_prepend(str(tmp_path))
    user_laws.load_entry_points()
    assert any("broken_laws_nowhere" in e for e in user_laws.entry_point_errors())
    assert "could not load entry point broken" in capsys.readouterr().err
