"""benchmarks.tune.study: the objective, bad input, a tiny study's files, its best trial reproduced
by
benchmarks.run, and a study killed with SIGKILL that the same command completes (and, with one
worker, completes with the same trials as an uninterrupted one)."""

from __future__ import annotations

import json
import math
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml
from cli_env import warnings_env
from figcheck import png_colours

from benchmarks import run as run_mod
from benchmarks.gate.regress import DEFAULT_TOLERANCES
from benchmarks.tune import study as tune
from benchmarks.tune.report import PROCESS_COLUMNS, pareto_front
from vmsctl.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
#: a tiny study: 1.5 s runs, steady state after 0.5 s, 4 trials (2 random, then TPE)
TINY = ["controller=csma", "scenario=short", "scenario.duration=1.5", "scenario.transient=0.5",
        "tune.n_trials=4", "tune.startup_trials=2"]
REF = {"status": "ok", "pos_mean_cm": 2.0, "ori_mean": 0.04, "energy_thrusters": 100.0,
       "energy_joints": 10.0, "saturated_fraction_thrusters": 0.02,
       "saturated_fraction_joints": 0.0}


# ---------------------------------------------------------------------------- objective
def test_score_normalises_by_the_reference_and_penalises_infeasible_runs():
    t = tune.TuneConf()
    assert tune.score(REF, REF, t)["objective"] == pytest.approx(1.0)  # the reference scores 1
    assert tune.score(REF, REF, t)["feasible"]  # the reference meets the fairness rule
    good = dict(REF, pos_mean_cm=0.5, ori_mean=0.02, energy_thrusters=99.0)
    s = tune.score(good, REF, t)
    assert s["feasible"] and s["objective"] == pytest.approx(0.5 * 0.25 + 0.5 * 0.5)
    # energy 3 % above the reference's: infeasible under the fairness rule (energy <= ref's)
    hot = dict(good, energy_joints=10.3)
    s = tune.score(hot, REF, t)
    assert not s["feasible"] and s["violation"] == pytest.approx(10.3 / 10 - 1)
    assert s["objective"] == pytest.approx(s["error"] + t.penalty * (1 + s["violation"]))
    # saturation: limit ref + 0.005 -> 0.025 (thrusters), 0.005 (joints: the reference's 0)
    assert s["saturation_limit_thrusters"] == pytest.approx(0.025)
    assert s["saturation_limit_joints"] == pytest.approx(0.005)
    assert not tune.score(dict(good, saturated_fraction_joints=0.006), REF, t)["feasible"]
    assert tune.score(dict(good, saturated_fraction_joints=0.004), REF, t)["feasible"]
    assert not tune.score(dict(good, saturated_fraction_thrusters=0.026), REF, t)["feasible"]
    # a diverged run is a result with the largest score
    s = tune.score(dict(good, status="diverged", pos_mean_cm=None), REF, t)
    assert not s["feasible"] and s["objective"] == 10 * t.penalty


def test_the_fairness_rule_is_the_default_and_any_other_budget_an_override():
    # issue 26 item 4: feasible = energy <= the reference's and saturation <= the
    # reference's + a floor (0.005); the old 1.2 x / 1.5 x rule is an explicit override
    t = tune.TuneConf()
    assert (t.energy_budget, t.saturation_budget, t.saturation_floor,
            t.saturation_margin) == (1.0, 1.0, 0.0, 0.005)
    assert tune.budget_overrides(t) == {}
    assert tune.feasibility_text(t).startswith("the fairness rule: energy_<g> <= ref and "
                                               "saturated_fraction_<g> <= ref + 0.005")
    old = tune.load_tune_conf("csma", ["tune.energy_budget=1.2", "tune.saturation_budget=1.5",
                                       "tune.saturation_floor=0.01",
                                       "tune.saturation_margin=0"])
    assert tune.budget_overrides(old) == {"energy_budget": 1.2, "saturation_budget": 1.5,
                                          "saturation_floor": 0.01, "saturation_margin": 0}
    assert "OVERRIDE of the fairness rule (tune.energy_budget=1.2 (rule: 1)" in \
        tune.feasibility_text(old)
    good = dict(REF, pos_mean_cm=0.5, energy_thrusters=119.0, saturated_fraction_joints=0.014)
    assert tune.score(good, REF, old)["feasible"]  # 1.2 x energy, 1.5 x max(ref, 0.01)
    assert tune.score(good, REF, old)["saturation_limit_thrusters"] == pytest.approx(0.03)
    assert not tune.score(good, REF, t)["feasible"]
    # no floor and no margin: a reference that never saturates allows no saturation at all
    zero = tune.load_tune_conf("csma", ["tune.saturation_margin=0"])
    assert not tune.score(dict(REF, saturated_fraction_joints=1e-4), REF, zero)["feasible"]
    assert tune.score(REF, REF, zero)["feasible"]


def test_a_short_scenario_over_budget_is_said_at_the_start():
    # issue 27 item 12: on scenario=short the first transient dominates the energy; measured
    # (docs/tuning.md): no csma trial of 16 met the budget there, so the study says so
    t = tune.TuneConf()
    short = tune.compose_experiment(["controller=csma", "scenario=short"])
    paper = dict(REF, energy_thrusters=174.7, energy_joints=17.79)
    note = tune.short_budget_note("csma", t, short, REF, paper)
    assert note == ("[tune csma] note: on scenario short (7 s, transient 5 s) the energy is "
                    "dominated by the first transient: the paper gains use 1.78 x the "
                    "reference's (budget 1 x): the budget may be out of reach on this scenario "
                    "(docs/tuning.md); tune on the plant's 20 s scenario for a set to ship")
    assert tune.short_budget_note("csma", t, short, REF, REF) is None  # within the budget
    full = tune.compose_experiment(["controller=csma", "scenario=paper"])
    assert tune.short_budget_note("csma", t, full, REF, paper) is None  # 15 s steady state


def test_pareto_front():
    x, y = [1.0, 2.0, 0.5, 3.0, math.nan], [3.0, 1.0, 4.0, 0.5, 0.1]
    assert pareto_front(x, y) == [2, 0, 1, 3]
    assert pareto_front([1.0, 2.0], [1.0, 2.0]) == [0]


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(("override", "key"), [
    ("tune.space.foo=[1,2]", "tune.space.foo"),  # not a gain
    ("tune.space.ks=[1,2]", "tune.space.ks"),  # (12) has no K_s: law=standard below
    ("tune.space.kp=[5,1]", "tune.space.kp"),  # reversed
    ("tune.space.kp=[]", "tune.space.kp"),  # empty
    ("tune.space.kp=[0,1]", "tune.space.kp"),  # log-uniform needs low > 0
    ("tune.energy_budget=0", "tune.energy_budget"),
    ("tune.saturation_budget=-1", "tune.saturation_budget"),
    ("tune.n_trials=0", "tune.n_trials"),
    ("tune.n_jobs=0", "tune.n_jobs"),
    ("tune.worker_offset=-1", "tune.worker_offset"),
    ("tune.nope=1", "tune.nope"),
    ("tune.batch_size=0", "tune.batch_size"),
    ("tune.saturation_margin=-0.1", "tune.saturation_margin"),
    ("tune.reference=nosuch", "tune.reference"),
    ("tune.space.k1=[1,2]", "tune.space.k1"),  # a super-twisting gain: not one of csma's
    ("tune.space.kd_scale=[0.5,2]", "tune.space.kd_scale"),  # kd is searched as well
    ("gsta:tune.space.ki=[1,2]", "tune.space.ki"),  # TPIK's, not gsta's
    ("gsta:tune.space.k3=[2,1]", "tune.space.k3"),  # reversed
    ("tpik:tune.space.dls_damping_scale=[0,1]", "tune.space.dls_damping_scale"),
])
def test_bad_input_is_one_line_and_exit_2(override, key, tmp_path, capsys):
    law, _, override = override.rpartition(":")
    law = law or ("standard" if "tune.space.ks" in override else "csma")
    rc = tune.main([f"controller={law}", override, f"tune.dir={tmp_path / 's'}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith(f"vmsctl: error: ConfigError: {key}="), err
    assert not (tmp_path / "s").exists()  # nothing ran, nothing written


# ---------------------------------------------------------------------------- spaces, gains
def test_every_shipped_space_is_valid_on_every_plant_and_holds_the_configured_gains():
    # conf/tune/<law>.yaml for the paper laws and the baselines, on each plant (plant_space
    # where it has one): only the law's gains, and the composed config's gains (a factor 1 for
    # a <gain>_scale) inside the range, so the study's first trial is the configured set
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    import benchmarks

    laws = sorted(p.stem for p in tune.TUNE_CONF_DIR.glob("*.yaml"))
    assert {"standard", "hydrodynamic", "smc", "csma", "sta", "gsta", "osc", "osc_successive",
            "tpik"} <= set(laws)
    with initialize_config_dir(config_dir=str(benchmarks.CONF_DIR), version_base="1.3"):
        ctrls = {(law, plant): OmegaConf.to_container(compose(
            config_name="config", overrides=[f"controller={law}", f"plant={plant}"]).controller,
            resolve=True) for law in laws for plant in ("aiauv", "uvms", "space")}
    for (law, plant), ctrl in ctrls.items():
        t = tune.load_tune_conf(law, [], plant)
        assert set(t.space) <= {*tune.law_gains(law),
                                *(g + tune.SCALE for g in tune.law_gains(law))}, law
        for g, (lo, hi) in t.space.items():
            v = 1.0 if g.endswith(tune.SCALE) else ctrl[g]
            assert isinstance(v, (int, float)) and lo < v < hi, (law, plant, g, v)
    assert set(tune.load_tune_conf("csma", [], "uvms").space) == {"kp", "kd_scale", "ks_scale"}
    assert set(tune.load_tune_conf("csma", [], "aiauv").space) == {"kp", "kd", "ks"}
    # an override edits the plant's space
    assert tune.load_tune_conf("csma", ["tune.space.kp=[1,2]"], "uvms").space["kp"] == [1, 2]


def test_scale_factors_keep_a_per_task_vector_and_the_gain_set_has_the_laws_keys():
    ctrl = tune.compose_experiment(["controller=smc", "plant=uvms"])["controller"]
    g = tune.resolve_gains(ctrl, {"kp": 2.5, "kd_scale": 2.0, "ks_scale": 0.5})
    assert g["kp"] == 2.5
    assert g["kd"][0] == [2 * v for v in ctrl["kd"][0]] and g["kd"][2] == 2 * ctrl["kd"][2]
    assert g["ks"][1][0] == float(f"{0.5 * ctrl['ks'][1][0]:.4g}")
    assert len(g["ks"]) == len(ctrl["ks"]) and len(g["ks"][1]) == 6
    run = tune.with_gains(tune.compose_experiment(["controller=smc", "plant=uvms"]), g)
    assert run["controller"]["kd"] == g["kd"] and run["controller"]["gain_set"] == "tuned"
    assert tune.set_gains(ctrl) == ("kp", "kd", "ks")
    gsta = tune.compose_experiment(["controller=gsta"])["controller"]
    assert tune.set_gains(gsta) == ("kp", "kd", "ks", "k1", "k2", "k3")
    tpik = tune.compose_experiment(["controller=tpik"])["controller"]
    assert tune.set_gains(tpik) == ("kp", "kd", "ks", "ki", "dls_damping")


def test_a_mistyped_tune_key_suggests_the_right_one(tmp_path, capsys):
    # issue 27 item 12: the run CLI's "did you mean" (benchmarks.run.unknown_key_message)
    assert tune.main(["controller=csma", "tune.n_trial=3", f"tune.dir={tmp_path / 's'}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("vmsctl: error: ConfigError: tune.n_trial=3 is not a config key: "
                             "expected a key of tune (one of n_trials, n_jobs,"), err
    assert err[0].endswith("; did you mean tune.n_trials?"), err
    assert not (tmp_path / "s").exists()


def _journal_study(tmp_path, t, code, identity="id"):
    return tune.open_study(t, tmp_path, identity, code)


def test_a_study_of_other_code_or_batch_size_is_refused(tmp_path):
    # issue 27 item 3: the study's identity includes the code (code and MJCF hashes, library
    # versions); a resume with other code or another batch size would mix trial sequences
    t = tune.TuneConf(study_name="s")
    code = {"code_sha256": "c" * 64, "mjcf_sha256": "d" * 64, "versions": {"mujoco": "4.2.0"}}
    study = _journal_study(tmp_path, t, code)
    assert study.user_attrs["code"] == code and study.user_attrs["batch_size"] == 2
    _journal_study(tmp_path, t, code)  # the same code: resumed
    for other, want in (({**code, "code_sha256": "e" * 64}, "code hash cccccccccccc != eeee"),
                        ({**code, "mjcf_sha256": "e" * 64}, "plant MJCF hash dddddddddddd"),
                        ({**code, "versions": {"mujoco": "4.3.0"}},
                         "library versions mujoco 4.2.0 != 4.3.0")):
        with pytest.raises(ConfigError, match="other code") as err:
            _journal_study(tmp_path, t, other)
        assert want in str(err.value) and "use a new tune.dir" in str(err.value)
    with pytest.raises(ConfigError, match="tune.batch_size=4 is invalid: expected 2"):
        _journal_study(tmp_path, tune.TuneConf(study_name="s", batch_size=4), code)
    with pytest.raises(ConfigError, match="another configuration"):
        _journal_study(tmp_path, t, code, identity="other")
    # a study written before the code was recorded is refused too
    old = tune.open_study(tune.TuneConf(study_name="old"), tmp_path, "id")
    assert "code" not in old.user_attrs
    with pytest.raises(ConfigError, match="no code identity recorded"):
        _journal_study(tmp_path, tune.TuneConf(study_name="old"), code)


def test_cached_reference_is_rerun_for_other_code(tmp_path, monkeypatch, capsys):
    # issue 27 item 3: reference.json / paper.json are reused only for the same config and
    # the same code (code, MJCF, versions)
    calls = []
    monkeypatch.setattr(tune, "run_metrics", lambda c: calls.append(1) or {"status": "ok",
                                                                           "n": len(calls)})
    container = tune.compose_experiment(["controller=standard", "scenario=short"])
    path = tmp_path / "reference.json"
    assert tune._cached_run(path, container, "ref") == {"status": "ok", "n": 1}
    assert tune._cached_run(path, container, "ref")["n"] == 1  # cached
    doc = json.loads(path.read_text())
    assert doc["code"] == run_mod.code_identity(container)
    doc["code"]["code_sha256"] = "0" * 64
    path.write_text(json.dumps(doc))
    assert tune._cached_run(path, container, "ref")["n"] == 2
    assert f"{path} is of code hash 000000000000 != " in capsys.readouterr().out
    doc = json.loads(path.read_text())
    del doc["code"]  # a cache of the older tuner (no code recorded): run again
    path.write_text(json.dumps(doc))
    assert tune._cached_run(path, container, "ref")["n"] == 3


def test_bad_experiment_override_is_one_line_and_exit_2(tmp_path, capsys):
    assert tune.main(["controller=nosuch", f"tune.dir={tmp_path}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vmsctl: error: ConfigError: controller=nosuch")


# ---------------------------------------------------------------------------- real studies
def _env():
    return warnings_env(dict(os.environ))


def _tune(args, timeout=600):
    return subprocess.run([sys.executable, "-m", "benchmarks.tune", *args], cwd=ROOT,
                          env=_env(), capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny") / "study"
    p = _tune([*TINY, f"tune.dir={out}"])
    assert p.returncode == 0, p.stderr[-3000:]
    return out, p.stdout


def _complete_gains(out: Path) -> list[tuple]:
    df = pd.read_csv(out / "trials.csv")
    done = df[df["state"] == "COMPLETE"].sort_values("number")
    return [tuple(r) for r in done[["kp", "kd", "ks"]].itertuples(index=False)]


def test_tiny_study_writes_its_files(tiny_study):
    out, stdout = tiny_study
    for name in ("trials.csv", "best.yaml", "reference.json", "paper.json", "study.journal"):
        assert (out / name).stat().st_size > 0, name
    for name in ("reference.json", "paper.json"):  # the cached runs: metrics of an ok run
        cached = json.loads((out / name).read_text())
        assert cached["metrics"]["status"] == "ok" and cached["metrics"]["pos_mean_cm"] > 0
    # the objective's running best (black), the reference's line (grey); the points
    png_colours(out / "objective.png", ["k", "0.5"], min_pixels=50)
    png_colours(out / "pareto.png", ["C3", "0.5"], min_pixels=50)  # reference star, budget
    assert sum(line.startswith("[tune csma] trial ") for line in stdout.splitlines()) == 4
    df = pd.read_csv(out / "trials.csv")
    assert list(df["state"]) == ["COMPLETE"] * 4
    for col in ("objective", "feasible", "status", "kp", "kd", "ks", "pos_mean_cm", "ori_mean",
                "energy_thrusters", "energy_joints", "saturated_fraction_thrusters"):
        assert col in df.columns, col
    assert df["ks"].nunique() == 4  # searched; its range is the csma space
    lo, hi = yaml.safe_load((tune.TUNE_CONF_DIR / "csma.yaml").read_text())["space"]["ks"]
    assert df["ks"].between(lo, hi).all()
    best = yaml.safe_load((out / "best.yaml").read_text())
    ref = json.loads((out / "reference.json").read_text())
    assert best["reference"]["law"] == "standard"
    assert best["reference"]["metrics"]["pos_mean_cm"] == ref["metrics"]["pos_mean_cm"]
    assert best["plant"] == "aiauv" and best["study"]["seed"] == 0
    assert best["study"]["trials"] == {"COMPLETE": 4}
    row = df[df["number"] == best["trial"]].iloc[0]
    assert best["gain_sets"]["tuned"] == {k: row[k] for k in ("kp", "kd", "ks")}
    # the best is the feasible trial of least error, else the least objective
    feas = df[df["feasible"]]
    want = feas["error"].min() if len(feas) else df["objective"].min()
    assert best["objective"]["error" if len(feas) else "value"] == pytest.approx(want)


def test_best_is_reproduced_by_a_single_run(tiny_study, tmp_path):
    out, _ = tiny_study
    best = yaml.safe_load((out / "best.yaml").read_text())
    cmd = shlex.split(best["reproduce"])
    assert cmd[:3] == ["python", "-m", "benchmarks.run"]
    p = subprocess.run([sys.executable, *cmd[1:], f"hydra.run.dir={tmp_path}", "quiet=true"],
                       cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["provenance"]["config"]["controller"]["kp"] == best["gain_sets"]["tuned"]["kp"]
    for key, tol in DEFAULT_TOLERANCES.items():
        assert abs(m[key] - best["metrics"][key]) <= tol.allowed(best["metrics"][key]), key


def test_kill_then_the_same_command_completes_the_same_study(tiny_study, tmp_path):
    out = tmp_path / "study"
    args = [*TINY, f"tune.dir={out}"]
    seen = []
    deadline = time.monotonic() + 600
    with subprocess.Popen([sys.executable, "-m", "benchmarks.tune", *args], cwd=ROOT,
                          env=_env(), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                          text=True) as proc:  # its pipe closed at the end (no ResourceWarning)
        for line in proc.stdout:  # kill -9 while trial 2 runs (its predecessor just reported)
            seen.append(line)
            if line.startswith("[tune csma] trial 1 ") or time.monotonic() > deadline:
                proc.send_signal(signal.SIGKILL)
                break
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, seen
    p = _tune(args)
    assert p.returncode == 0, p.stderr[-3000:]
    df = pd.read_csv(out / "trials.csv")
    assert (df["state"] == "COMPLETE").sum() == 4  # none lost, none extra
    assert set(df["state"]) <= {"COMPLETE", "FAIL"}
    # one worker: the resumed study has the uninterrupted one's trials (same gains, in order)
    assert _complete_gains(out) == _complete_gains(tiny_study[0])


def test_two_workers_give_the_same_trials_as_one(tiny_study, tmp_path):
    # issue 26 item 4: trials asked in fixed batches (tune.batch_size) and told back in trial
    # order: tune.n_jobs=2 gives n_jobs=1's trials.csv (but for the pid and timing columns)
    out = tmp_path / "study"
    p = _tune([*TINY, f"tune.dir={out}", "tune.n_jobs=2"])
    assert p.returncode == 0, p.stderr[-3000:]
    one = pd.read_csv(tiny_study[0] / "trials.csv")
    two = pd.read_csv(out / "trials.csv")
    assert list(one.columns) == list(two.columns)
    assert set(PROCESS_COLUMNS) <= set(one.columns)
    assert len(set(one["kp"])) == 4  # 4 distinct trials, TPE's included (2 startup)
    pd.testing.assert_frame_equal(one.drop(columns=list(PROCESS_COLUMNS)),
                                  two.drop(columns=list(PROCESS_COLUMNS)))
    b1 = yaml.safe_load((tiny_study[0] / "best.yaml").read_text())
    b2 = yaml.safe_load((out / "best.yaml").read_text())
    assert (b2["study"]["n_jobs"], b2["study"]["batch_size"]) == (2, 2)
    assert b2["gain_sets"] == b1["gain_sets"] and b2["trial"] == b1["trial"]
    assert b2["budgets"]["rule"] == "fairness" and b2["budgets"]["overrides"] == {}


def test_summary_table_of_the_shipped_studies():
    from benchmarks.tune.report import summary_markdown, summary_rows

    files = sorted((ROOT / "benchmarks" / "tuned").glob("*/best.yaml"))
    assert len(files) >= 4
    rows = summary_rows(files)
    assert len(rows) == 2 * len(files)
    for f in files:
        best = yaml.safe_load(f.read_text())
        mine = [r for r in rows if (r["plant"], r["controller"]) == (best["plant"],
                                                                        best["controller"])]
        assert [r["gains"] for r in mine] == [best["paper_gains"]["gain_set"], "tuned"], f
        assert mine[1]["pos_mean_cm"] == best["metrics"]["pos_mean_cm"]
        assert mine[1]["error"] == best["objective"]["error"]
        assert mine[1]["feasible"] == best["feasible"]
        if best["controller"] == "standard":  # its plant gains are the reference itself
            assert mine[0]["energy_x_ref"] == (1.0, 1.0) and mine[0]["error"] == 1.0
    text = summary_markdown(files)
    assert text.count("\n") == 1 + len(rows) and "| aiauv | (12) standard | tuned |" in text
