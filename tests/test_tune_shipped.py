"""benchmarks.tune.shipped: the one command that re-makes every shipped tuned set (issue 26
item 4): the studies it runs, its refusal of a checkout that is not clean, and the gain set it
writes into a controller config (the rest of the file kept)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from benchmarks.tune import shipped as ts

ROOT = Path(__file__).resolve().parent.parent


def test_every_shipped_study_is_one_command(capsys, monkeypatch):
    # the shipped dirs are exactly the plant x law studies the command runs
    shipped = sorted(p.name for p in (ROOT / "benchmarks" / "tuned").iterdir() if p.is_dir())
    assert shipped == sorted(f"{p}-{law}" for p in ts.PLANT_SCENARIOS for law in ts.shipped_laws())
    assert ts.main(["--dry-run", "--plants", "uvms", "--laws", "csma", "tune.n_jobs=2"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and out[0].endswith(
        "-m benchmarks.tune controller=csma plant=uvms scenario=uvms tune.n_trials=30 "
        "tune.seed=0 tune.dir=" + out[0].split("tune.dir=")[1].split()[0] + " tune.n_jobs=2")
    assert "studies/shipped-" in out[0]


@pytest.mark.parametrize("argv", [["--plants", "mars"], ["--laws", "pid"], ["controller=smc"]])
def test_bad_input_is_one_line_and_exit_2(argv, capsys):
    assert ts.main(["--dry-run", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vmsctl: error: ConfigError: "), err


def test_a_checkout_that_is_not_clean_is_refused(monkeypatch, capsys):
    ran = []
    monkeypatch.setattr(ts.subprocess, "run", lambda *a, **k: ran.append(a))
    for info in ({"commit": "a" * 40, "dirty": True, "untracked": 0},
                 {"commit": "a" * 40, "dirty": False, "untracked": 3}):
        monkeypatch.setattr(ts.provenance, "git_info", lambda info=info: info)
        assert ts.main(["--plants", "aiauv", "--laws", "csma"]) == 2
        err = capsys.readouterr().err
        assert "expected a clean tree" in err and "--allow-dirty" in err
    assert ran == []  # nothing ran
    monkeypatch.setattr(ts.provenance, "git_info", lambda: None)
    assert ts.main(["--plants", "aiauv", "--laws", "csma"]) == 2


def test_the_gain_set_replaces_its_entry_and_keeps_the_rest(tmp_path):
    f = tmp_path / "csma.yaml"
    shutil.copy(ROOT / "conf" / "controller" / "csma.yaml", f)
    before = yaml.safe_load(f.read_text())
    best = yaml.safe_load((ROOT / "benchmarks" / "tuned" / "uvms-csma" / "best.yaml").read_text())
    best["gain_sets"]["tuned"]["kp"] = 12.34
    ts.write_gain_set(f, "tuned_uvms", ts.gain_set_block("uvms", "csma", best))
    after = yaml.safe_load(f.read_text())
    assert after["gain_sets"]["tuned_uvms"]["kp"] == 12.34
    assert after["gain_sets"]["tuned_uvms"]["kd"] == best["gain_sets"]["tuned"]["kd"]
    rest = {k: v for k, v in after["gain_sets"].items() if k != "tuned_uvms"}
    assert rest == {k: v for k, v in before["gain_sets"].items() if k != "tuned_uvms"}
    assert {k: v for k, v in after.items() if k != "gain_sets"} == \
        {k: v for k, v in before.items() if k != "gain_sets"}
    text = f.read_text()
    assert "# provenance: benchmarks/tuned/uvms-csma/best.yaml" in text
    assert text.count("tuned_uvms:") == 1
    # a plant without an entry yet: added at the end of the mapping
    ts.write_gain_set(f, "tuned_mars", ["  tuned_mars:", "    kp: 1.0"])
    assert yaml.safe_load(f.read_text())["gain_sets"]["tuned_mars"] == {"kp": 1.0}
    assert yaml.safe_load(f.read_text())["kp"] == before["kp"]


class _Done:
    returncode = 0


def test_install_needs_every_study_of_the_commit(tmp_path, monkeypatch, capsys):
    # the studies ran (subprocess stubbed); their best.yaml must record the re-make's commit
    # on a clean tree, else nothing is installed; then files and the conf set are installed
    commit = "a" * 40
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(ts.provenance, "git_info",
                        lambda: {"commit": commit, "dirty": False, "untracked": 0})
    monkeypatch.setattr(ts.subprocess, "run", lambda *a, **k: _Done())
    monkeypatch.setattr(ts, "SHIPPED_DIR", tmp_path / "tuned")
    monkeypatch.setattr(ts, "CONTROLLER_DIR", tmp_path / "controller")
    (tmp_path / "controller").mkdir()
    shutil.copy(ROOT / "conf" / "controller" / "csma.yaml", tmp_path / "controller")
    src = ROOT / "benchmarks" / "tuned" / "aiauv-csma"
    stage = tmp_path / "studies" / f"shipped-{commit[:12]}" / "aiauv-csma"
    shutil.copytree(src, stage)
    (stage / "study.journal").write_text("{}\n")
    best = yaml.safe_load((src / "best.yaml").read_text())
    for prov, why in (({"commit": "b" * 40, "dirty": False}, "commit bbbbbbbbbbbb"),
                      ({"commit": commit, "dirty": True}, "a tree that was not clean")):
        (stage / "best.yaml").write_text(yaml.safe_dump(dict(best, provenance=prov)))
        assert ts.main(["--plants", "aiauv", "--laws", "csma"]) == 1
        assert f"aiauv-csma ({why}); nothing installed" in capsys.readouterr().err
        assert not (tmp_path / "tuned").exists()
    best["gain_sets"]["tuned"]["kp"] = 2.5
    (stage / "best.yaml").write_text(yaml.safe_dump(dict(best, provenance={
        "commit": commit, "dirty": False, "untracked": 0})))
    assert ts.main(["--plants", "aiauv", "--laws", "csma"]) == 0
    for name in ("best.yaml", "trials.csv", "objective.png", "pareto.png", "study.journal"):
        assert (tmp_path / "tuned" / "aiauv-csma" / name).is_file(), name
    conf = yaml.safe_load((tmp_path / "controller" / "csma.yaml").read_text())
    assert conf["gain_sets"]["tuned_aiauv"] == {"kp": 2.5, "kd": 3.0, "ks": 5.0}
