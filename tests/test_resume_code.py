"""Resume and the code's identity (issue 18, item 12).

A result is re-used only where it came from the same code: its provenance's ``code_sha256``
(:func:`vmsctl.provenance.code_hash`, the sources of ``vmsctl/`` and the harness) and
``mjcf_sha256`` (the plant file) must equal the running code's. End to end: a sweep's result
whose recorded code hash differs (as after an edit of a law) is re-run with one line saying
why; the same result with the running code's hash is skipped.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from cli_env import warnings_env

from benchmarks import run as run_mod
from vmsctl import provenance

ROOT = Path(__file__).resolve().parent.parent
SWEEP = ["-m", "controller=csma", "controller.kp=3", "scenario.duration=0.2",
         "scenario.transient=0.1", "quiet=true", "+hydra.callbacks.aggregate.figures=false"]


def _cli(args) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items()
           if k not in ("HYDRA_FULL_ERROR", run_mod.NO_RESUME_ENV, run_mod._IMPLIED_FULL_ERROR)}
    env = warnings_env(env)
    return subprocess.run([sys.executable, "-m", "benchmarks.run", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)


def test_code_hash_sees_a_source_edit_and_ignores_caches(tmp_path):
    src = _code_copy(tmp_path)
    h0 = provenance.code_hash.__wrapped__(src)
    assert h0 == provenance.code_hash()  # the copy is the running code
    (src / "vmsctl" / "__pycache__").mkdir(exist_ok=True)
    (src / "vmsctl" / "__pycache__" / "laws.cpython.pyc").write_bytes(b"\0junk")
    (src / "README.md").write_text("docs are not code\n")
    assert provenance.code_hash.__wrapped__(src) == h0
    laws = src / "vmsctl" / "control" / "laws" / "base.py"  # a module of a subpackage
    laws.write_text(laws.read_text() + "\n# an edited law\n")
    assert provenance.code_hash.__wrapped__(src) != h0
    # a file moved to another name is another code, even with the same bytes
    laws.write_text(laws.read_text().replace("\n# an edited law\n", ""))
    assert provenance.code_hash.__wrapped__(src) == h0
    laws.rename(laws.with_name("base2.py"))
    assert provenance.code_hash.__wrapped__(src) != h0


def _code_copy(tmp_path: Path) -> Path:
    """The hashed sources (the .py files of vmsctl/, benchmarks/, hydra_plugins/) copied under
    tmp_path."""
    src = tmp_path / "proj"
    for d in ("vmsctl", "benchmarks", "hydra_plugins"):
        for f in (ROOT / d).rglob("*.py"):
            if "__pycache__" not in f.parts:
                (src / f.relative_to(ROOT)).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy(f, src / f.relative_to(ROOT))
    return src


def test_code_hash_covers_the_whole_harness_and_the_launcher_plugin(tmp_path):
    # issue 27 item 3: an edit of the aggregation, the tuner or the Slurm launcher is another
    # code (the old hash covered only benchmarks/__init__.py and run.py); conf/ is not hashed
    src = _code_copy(tmp_path)
    h0 = provenance.code_hash.__wrapped__(src)
    assert h0 == provenance.code_hash()
    for rel in ("benchmarks/sweep/aggregate.py", "benchmarks/tune/study.py",
                "hydra_plugins/vmsctl_launcher/slurm_launcher.py"):
        f = src / rel
        text = f.read_text()
        f.write_text(text + "\n# edited\n")
        assert provenance.code_hash.__wrapped__(src) != h0, rel
        f.write_text(text)
    (src / "conf").mkdir()
    (src / "conf" / "config.yaml").write_text("# a config comment\n")
    assert provenance.code_hash.__wrapped__(src) == h0


def test_mjcf_hash_follows_includes_and_assets(tmp_path):
    # issue 27 item 3: the model's <include>d files and its mesh / texture files are part of
    # the plant; paths as MuJoCo resolves them (compiler meshdir / texturedir)
    (tmp_path / "parts").mkdir()
    (tmp_path / "meshes").mkdir()
    (tmp_path / "tex").mkdir()
    (tmp_path / "main.xml").write_text(
        '<mujoco><compiler meshdir="meshes" texturedir="tex"/>'
        '<include file="parts/arm.xml"/></mujoco>')
    (tmp_path / "parts" / "arm.xml").write_text(
        '<mujoco><asset><mesh name="m" file="link.obj"/>'
        '<texture name="t" type="2d" file="skin.png"/></asset>'
        '<worldbody><geom type="mesh" mesh="m"/></worldbody></mujoco>')
    obj = tmp_path / "meshes" / "link.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    png = tmp_path / "tex" / "skin.png"
    png.write_bytes(b"\x89PNG fake")
    cfg = {"plant": {"mjcf": str(tmp_path / "main.xml")}}
    files = provenance.mjcf_files(tmp_path / "main.xml")
    assert files == [(tmp_path / "main.xml", True), (tmp_path / "parts" / "arm.xml", True),
                     (obj, True), (png, True)]
    h0 = provenance.mjcf_hash(cfg)
    for f, edit in ((tmp_path / "parts" / "arm.xml", b"<!-- -->"), (obj, b"# c\n"),
                    (png, b"\0")):
        data = f.read_bytes()
        f.write_bytes(data + edit)
        assert provenance.mjcf_hash(cfg) != h0, f
        f.write_bytes(data)
    assert provenance.mjcf_hash(cfg) == h0
    obj.unlink()  # a missing asset is another model too (MuJoCo would not load it)
    assert provenance.mjcf_hash(cfg) not in (h0, None)
    # a model without other files keeps the hash of its bytes (what older results recorded)
    xml = ROOT / "mjcf" / "aiauv" / "aiauv.xml"
    assert provenance.mjcf_files(xml) == [(xml, True)]
    assert provenance.mjcf_hash({"plant": {"mjcf": str(xml)}}) == hashlib.sha256(
        xml.read_bytes()).hexdigest()


def test_a_result_of_other_library_versions_is_not_reused(tmp_path):
    # issue 27 item 3: a mujoco / numpy / numba upgrade re-runs the jobs
    code = run_mod.code_identity({"plant": {"mjcf": "mjcf/aiauv/aiauv.xml"}})
    assert {"mujoco", "numpy", "scipy", "numba", "llvmlite", "hydra", "omegaconf",
            "python"} <= set(code["versions"])
    m = {"status": "ok", "provenance": {"config_sha256": "a" * 64, **code}}
    (tmp_path / "metrics.json").write_text(json.dumps(m))
    assert run_mod.existing_result(tmp_path, "a" * 64, code) == (m, "")
    m["provenance"]["versions"] = dict(code["versions"], mujoco="4.1.0")
    (tmp_path / "metrics.json").write_text(json.dumps(m))
    got, why = run_mod.existing_result(tmp_path, "a" * 64, code)
    assert got is None and why == ("the result came from other library versions (mujoco 4.1.0 "
                                   f"!= {code['versions']['mujoco']})")


def test_mjcf_hash_is_the_plant_file(tmp_path):
    xml = (ROOT / "mjcf" / "aiauv" / "aiauv.xml").read_bytes()
    h = provenance.mjcf_hash({"plant": {"mjcf": "mjcf/aiauv/aiauv.xml"}})
    f = tmp_path / "p.xml"
    f.write_bytes(xml)
    assert provenance.mjcf_hash({"plant": {"mjcf": str(f)}}) == h
    f.write_bytes(xml + b"\n")
    assert provenance.mjcf_hash({"plant": {"mjcf": str(f)}}) != h
    assert provenance.mjcf_hash({"plant": {"mjcf": str(tmp_path / "none.xml")}}) is None


def test_existing_result_checks_the_code(tmp_path):
    code = {"code_sha256": "c" * 64, "mjcf_sha256": "d" * 64}
    m = {"status": "ok", "provenance": {"config_sha256": "a" * 64, **code}}
    (tmp_path / "metrics.json").write_text(json.dumps(m))
    assert run_mod.existing_result(tmp_path, "a" * 64, code) == (m, "")
    got, why = run_mod.existing_result(tmp_path, "a" * 64, {**code, "code_sha256": "e" * 64})
    assert got is None and why == ("the result came from other code (code hash cccccccccccc "
                                   "!= eeeeeeeeeeee)")
    got, why = run_mod.existing_result(tmp_path, "a" * 64, {**code, "mjcf_sha256": "e" * 64})
    assert got is None and "other plant MJCF" in why
    del m["provenance"]["code_sha256"]
    (tmp_path / "metrics.json").write_text(json.dumps(m))
    got, why = run_mod.existing_result(tmp_path, "a" * 64, code)
    assert got is None and "records no code hash" in why


def test_sweep_reruns_a_result_of_other_code(tmp_path):
    args = [*SWEEP, f"hydra.sweep.dir={tmp_path}"]
    r1 = _cli(args)
    assert r1.returncode == 0, r1.stderr
    f = tmp_path / "0" / "metrics.json"
    m = json.loads(f.read_text())
    assert m["provenance"]["code_sha256"] == provenance.code_hash()
    assert m["provenance"]["mjcf_sha256"] == provenance.mjcf_hash(m["provenance"]["config"])
    # the same code: skipped
    r2 = _cli(args)
    assert "skip (result exists" in r2.stdout, r2.stdout + r2.stderr
    # a result written by other code (what an edit of a law leaves behind): re-run, one line
    m["provenance"]["code_sha256"] = "0" * 64
    m["pos_mean_cm"] = 123.0
    f.write_text(json.dumps(m))
    r3 = _cli(args)
    assert r3.returncode == 0, r3.stderr
    assert "skip (result exists" not in r3.stdout
    why = [ln for ln in r3.stderr.splitlines() if ln.startswith("vmsctl: re-running")]
    assert why == [f"vmsctl: re-running {tmp_path / '0'}: the result came from other code "
                   f"(code hash 000000000000 != {provenance.code_hash()[:12]})"], r3.stderr
    m3 = json.loads(f.read_text())
    assert m3["provenance"]["code_sha256"] == provenance.code_hash()
    assert m3["pos_mean_cm"] != 123.0
