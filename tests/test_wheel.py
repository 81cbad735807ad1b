"""vmsctl installed as a package (issue 27, item 11): a non-editable wheel carries the configs
and the models as package data, so a short job and the doctor run from a directory with no
checkout in it. The wheel is built without build isolation and installed with ``--no-deps``
into a fresh virtual environment that sees this environment's packages through a ``.pth``
file (offline, seconds); the job uses the numpy backend without the compiled callback, so the
fresh install compiles no kernel."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

import vmsctl.config

ROOT = Path(__file__).resolve().parent.parent


def test_a_checkout_reads_its_own_conf_and_mjcf():
    assert vmsctl.config.CONF_DIR == ROOT / "conf"
    assert vmsctl.config.MJCF_DIR == ROOT / "mjcf"
    assert vmsctl.config.shipped_mjcf("mjcf/uvms/uvms.xml") == ROOT / "mjcf" / "uvms" / "uvms.xml"
    assert vmsctl.config.shipped_mjcf("my/model.xml") is None


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """A fresh venv with the wheel of this checkout installed; returns its python."""
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(tmp / "dist"), str(ROOT)], check=True, timeout=600,
                   capture_output=True)
    for left in ("build", "vmsctl.egg-info"):  # setuptools' in-tree leftovers (git-ignored)
        subprocess.run(["rm", "-rf", str(ROOT / left)], check=False)
    (wheel,) = (tmp / "dist").glob("vmsctl-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {"vmsctl/conf/config.yaml", "vmsctl/conf/controller/csma.yaml",
            "vmsctl/mjcf/aiauv/aiauv.xml", "vmsctl/mjcf/aiauv/scene.xml",
            "vmsctl/mjcf/uvms/uvms.xml", "vmsctl/mjcf/space/space.xml",
            "benchmarks/baselines/table2_short.csv"} <= names
    base = Path(getattr(sys, "_base_executable", sys.executable))
    subprocess.run([str(base), "-m", "venv", str(tmp / "venv")], check=True, timeout=300)
    py = tmp / "venv" / "bin" / "python"
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()"
                           "['purelib'])"], capture_output=True, text=True, check=True).stdout
    # this environment's packages (not its vmsctl: a .pth line adds no editable finder)
    Path(site.strip(), "zz_vmsctl_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index",
                    str(wheel)], check=True, timeout=300)
    return py


def _env() -> dict:
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}


@pytest.mark.slow
def test_the_wheel_runs_a_short_job_and_the_doctor_outside_the_checkout(installed, tmp_path):
    where = subprocess.run([str(installed), "-c", "import vmsctl, vmsctl.config as c; "
                            "print(vmsctl.__file__); print(c.CONF_DIR); print(c.MJCF_DIR)"],
                           cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=120)
    files = where.stdout.split()
    assert len(files) == 3 and all("site-packages" in f for f in files), where
    assert not any(str(ROOT) in f for f in files)
    r = subprocess.run([str(installed), "-m", "benchmarks.run", "scenario=short",
                        "scenario.duration=0.1", "scenario.transient=0.05",
                        "controller.backend=numpy", "sim.compiled=false", "quiet=true",
                        "hydra.run.dir=job"], cwd=tmp_path, env=_env(), capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    m = json.loads((tmp_path / "job" / "metrics.json").read_text())
    assert m["status"] == "ok" and m["provenance"]["mjcf_sha256"]
    d = subprocess.run([str(installed), "-m", "benchmarks.doctor", "controller.backend=numpy"],
                       cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=900)
    assert d.returncode == 0, d.stdout[-2000:] + d.stderr[-3000:]
    assert "findings" in d.stdout
    # a user's own model path still resolves against the working directory
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "mine.xml").write_text(
        (ROOT / "mjcf" / "aiauv" / "aiauv.xml").read_text())
    u = subprocess.run([str(installed), "-c", "from vmsctl.sim.experiment import resolve_mjcf; "
                        "print(resolve_mjcf('models/mine.xml'))"], cwd=tmp_path, env=_env(),
                       capture_output=True, text=True, timeout=120)
    assert u.returncode == 0 and u.stdout.strip() == "models/mine.xml", u
