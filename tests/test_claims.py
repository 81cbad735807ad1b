"""benchmarks.sweep.claims and benchmarks.sweep.stats on synthetic sweep dirs (files written here),
the CLIs'
exit 2 on a missing dir, and one real short Table 2 sweep end to end writing claims.csv."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from cli_env import pythonwarnings

from benchmarks.sweep import claims, stats

ROOT = Path(__file__).resolve().parent.parent

#: a sweep in which every claim holds (the paper's Table 2 numbers and SPEC §4's words)
HOLDING = {
    "standard": dict(pos_mean_cm=1.56, ori_mean=1.03e-2, energy_thrusters=100.0,
                     energy_joints=50.0, total_variation_thrusters=200.0,
                     total_variation_joints=100.0),
    "hydrodynamic": dict(pos_mean_cm=1.50, ori_mean=1.03e-2, energy_thrusters=101.0,
                         energy_joints=51.0, total_variation_thrusters=210.0,
                         total_variation_joints=105.0),
    "smc": dict(pos_mean_cm=0.07, ori_mean=0.13e-2, energy_thrusters=1000.0,
                energy_joints=600.0, total_variation_thrusters=5000.0,
                total_variation_joints=3000.0),
    "csma": dict(pos_mean_cm=0.24, ori_mean=0.16e-2, energy_thrusters=104.0,
                 energy_joints=56.5, total_variation_thrusters=220.0,
                 total_variation_joints=110.0),
}


def write_job(root: Path, num: int, law: str, metrics: dict, seed: int = 0,
              overrides: tuple[str, ...] = (), plant: str = "aiauv",
              config: dict | None = None) -> Path:
    """A job dir as a Hydra multirun leaves it: .hydra/{config,overrides,hydra}.yaml and
    metrics.json."""
    d = root / str(num)
    (d / ".hydra").mkdir(parents=True)
    cfg = {"controller": {"name": law, "sv_tol": 0.01}, "plant": {"name": plant}, "seed": seed,
           "warnings": {"saturation": 0.25, "sliding_margin": 0.0, "switch_rate": 5.0},
           **(config or {})}
    (d / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    ov = [f"controller={law}", f"seed={seed}", *overrides]
    (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(ov))
    (d / ".hydra" / "hydra.yaml").write_text(yaml.safe_dump({"hydra": {"job": {"num": num}}}))
    m = {"controller": law, "status": "ok", "warnings": [], **metrics}
    (d / "metrics.json").write_text(json.dumps(m))
    return d


def write_sweep(root: Path, table: dict, seeds=(0,)) -> Path:
    num = 0
    for law, m in table.items():
        for s in seeds:
            mm = m(s) if callable(m) else m
            write_job(root, num, law, mm, seed=s)
            num += 1
    return root


def by_id(df: pd.DataFrame) -> dict:
    return {r["id"]: r for r in df.to_dict("records")}


# ---------------------------------------------------------------------------- claims
def test_every_claim_holds_on_the_papers_numbers(tmp_path):
    df = claims.write_claims(write_sweep(tmp_path, HOLDING))
    assert list(df["id"]) == [c.id for c in claims.CLAIMS]
    assert list(df["id"]) == ["robust_beats_standard", "hydro_no_worse", "smc_beats_csma",
                              "smc_energy", "csma_energy", "smc_chatters",
                              "orientation_follows"]
    assert set(df["holds"]) == {"yes"}, df[["id", "holds", "numbers"]]
    assert set(df["plant"]) == {"aiauv"} and set(df["method"]) == {"point"}
    assert set(claims.CLAIM_COLUMNS) <= set(df.columns)
    r = by_id(df)
    assert "smc/standard = 0.0449" in r["robust_beats_standard"]["numbers"]
    assert r["csma_energy"]["numbers"] == ("energy_thrusters csma/standard = 1.04 (need within "
                                           "0.5..1.5); energy_joints csma/standard = 1.13 "
                                           "(need within 0.5..1.5)")
    csv = pd.read_csv(tmp_path / "claims.csv")
    assert list(csv.columns[:3]) == ["id", "statement", "plant"]
    assert "7 hold, 0 fail" in (tmp_path / "claims.md").read_text()


def test_claims_fail_with_their_numbers_and_measured_cause(tmp_path):
    bad = {k: dict(v) for k, v in HOLDING.items()}
    bad["smc"].update(pos_mean_cm=0.6, saturated_fraction_joints=0.4,
                      energy_thrusters=200.0, total_variation_joints=900.0)
    bad["csma"].update(sliding_margin_ee_pose=-0.42, sliding_margin_ee_pose_t=0.001,
                       energy_joints=80.0)
    bad["hydrodynamic"].update(pos_mean_cm=1.75, active_set_switch_rate=12.0)
    bad["hydrodynamic"]["warnings"] = ["joint limit: joint 3 pinned at its limit 40 % of the "
                                       "steady state (> warnings.pinned=0.1)"]
    r = by_id(claims.write_claims(write_sweep(tmp_path, bad)))
    rb = r["robust_beats_standard"]
    assert rb["holds"] == "no"
    assert "smc/standard = 0.385" in rb["numbers"]
    assert "smc/hydrodynamic = 0.343" in rb["numbers"]
    assert "smc: joints saturated 40 % of the run" in rb["cause"]
    # only the laws of the comparisons that fail are diagnosed (CSMA's pass here)
    assert "csma" not in rb["cause"]
    assert "csma: sliding margin ee_pose -0.42 at t = 0.001 s" in r["smc_beats_csma"]["cause"]
    assert r["hydro_no_worse"]["holds"] == "no"  # 1.75 / 1.56 = 1.12 > 1.10
    assert r["hydro_no_worse"]["numbers"] == ("pos_mean_cm hydrodynamic/standard = 1.12 "
                                              "(need <= 1.1)")
    assert "12 active-set switches per s" in r["hydro_no_worse"]["cause"]
    assert "joint 3 pinned at its limit 40 % of the steady state" in r["hydro_no_worse"]["cause"]
    assert r["smc_beats_csma"]["holds"] == "no"
    assert r["smc_energy"]["holds"] == "no"  # thrusters 200 / 104 = 1.92 < 3
    assert "energy_thrusters smc/csma = 1.92" in r["smc_energy"]["numbers"]
    assert r["csma_energy"]["holds"] == "no"  # joints 80 / 50 = 1.6 > 1.5
    assert r["smc_chatters"]["holds"] == "no"  # joints 900 / 110 = 8.2 < 10
    assert r["orientation_follows"]["holds"] == "yes"


def test_a_motor_pinned_at_its_limit_is_named_with_when(tmp_path):
    bad = {k: dict(v) for k, v in HOLDING.items()}
    bad["smc"]["pos_mean_cm"] = 35.4  # SMC loses control: smc_beats_csma fails
    root = write_sweep(tmp_path, bad)
    t = np.round(np.arange(0, 7.0, 0.01), 2)
    ts = pd.DataFrame({"t": t, "sat_motor3": (t >= 2.3).astype(int),
                       "sat_motor5": ((t >= 6.0) & (t < 6.5)).astype(int)})
    ts.to_csv(root / "2" / "timeseries.csv.gz", index=False)  # job 2 is smc
    (root / "2" / ".hydra" / "config.yaml").write_text(yaml.safe_dump(
        {"controller": {"name": "smc"}, "plant": {"name": "aiauv"}, "seed": 0,
         "scenario": {"transient": 5.0}}))
    r = by_id(claims.write_claims(root))
    cause = r["smc_beats_csma"]["cause"]
    # motor3 from t = 2.3 s to the end: 100 % of the steady state, 4.7 s long
    assert "smc: at a limit in the steady state: motor3 100 % (longest from t = 2.3 s for " \
           "4.7 s)" in cause
    assert "motor5" not in cause  # 0.5 s of the 2 s steady state: 25 %, not above 25 %


def test_a_marked_difference_below_the_thresholds_is_a_cause(tmp_path):
    bad = {k: dict(v) for k, v in HOLDING.items()}
    bad["hydrodynamic"].update(pos_mean_cm=5.42, saturated_fraction_thrusters=0.142,
                               active_set_switches=12)
    bad["standard"].update(saturated_fraction_thrusters=0.0102, active_set_switches=4)
    r = by_id(claims.write_claims(write_sweep(tmp_path, bad)))
    cause = r["hydro_no_worse"]["cause"]
    assert cause == ("hydrodynamic: thrusters saturated 14 % of the run vs standard's 1 %; "
                     "hydrodynamic: 12 active-set switches vs standard's 4")
    assert r["robust_beats_standard"]["holds"] == "yes"


def test_missing_laws_are_not_evaluated_and_diverged_fails(tmp_path):
    two = {k: HOLDING[k] for k in ("standard", "hydrodynamic")}
    r = by_id(claims.write_claims(write_sweep(tmp_path / "a", two)))
    assert r["hydro_no_worse"]["holds"] == "yes"
    assert r["smc_beats_csma"]["holds"] == "not evaluated"
    assert r["smc_beats_csma"]["cause"] == "not in the sweep: smc, csma"
    root = write_sweep(tmp_path / "b", {k: HOLDING[k] for k in ("standard", "hydrodynamic",
                                                                 "csma")})
    write_job(root, 9, "smc", {"pos_mean_cm": None, "status": "diverged",
                               "message": "non-finite state at t=1.2 s"})
    r = by_id(claims.write_claims(root))
    assert r["smc_beats_csma"]["holds"] == "no"
    assert "smc: status diverged (non-finite state at t=1.2 s)" in r["smc_beats_csma"]["cause"]
    assert r["hydro_no_worse"]["holds"] == "yes"


def test_a_lost_run_fails_its_claims_although_its_metrics_are_finite(tmp_path):
    root = write_sweep(tmp_path, {k: HOLDING[k] for k in ("standard", "hydrodynamic", "csma")})
    write_job(root, 9, "smc", {**HOLDING["smc"], "pos_mean_cm": 35.4, "status": "lost",
                               "message": "lost: 35.4 cm above the initial 17.3 cm"})
    r = by_id(claims.write_claims(root))
    assert r["smc_beats_csma"]["holds"] == "no"
    assert "smc lost (1 run)" in r["smc_beats_csma"]["numbers"]
    assert "smc: status lost" in r["smc_beats_csma"]["cause"]
    assert r["robust_beats_standard"]["holds"] == "no"
    assert r["hydro_no_worse"]["holds"] == "yes"


def test_a_failed_run_is_not_evaluated_with_its_message(tmp_path):
    root = write_sweep(tmp_path, {k: HOLDING[k] for k in ("standard", "hydrodynamic", "csma")})
    write_job(root, 9, "smc", {"status": "failed", "message": "no tuned gain set"})
    r = by_id(claims.write_claims(root))
    assert r["smc_energy"]["holds"] == "not evaluated"
    assert r["smc_energy"]["cause"] == "smc failed: no tuned gain set"


def test_claims_group_by_swept_keys(tmp_path):
    num = 0
    for gs in ("paper", "tuned"):
        for law, m in HOLDING.items():
            m = dict(m)
            if gs == "tuned" and law == "smc":
                m["pos_mean_cm"] = 1.0
            write_job(tmp_path, num, law, m, overrides=(f"controller.gain_set={gs}",))
            num += 1
    df = claims.write_claims(tmp_path)
    assert len(df) == 14 and "controller.gain_set" in df.columns
    rows = df[df["id"] == "smc_beats_csma"].set_index("controller.gain_set")["holds"]
    assert rows.to_dict() == {"paper": "yes", "tuned": "no"}


def _mc_table(smc_ratios):
    """Four laws over len(smc_ratios) seeds; SMC's error is csma's times the seed's ratio."""
    def law(name):
        def metrics(s):
            m = dict(HOLDING[name])
            m["pos_mean_cm"] = m["pos_mean_cm"] * (1 + 0.01 * s)
            if name == "smc":
                m["pos_mean_cm"] = HOLDING["csma"]["pos_mean_cm"] * (1 + 0.01 * s) \
                    * smc_ratios[s]
            return m
        return metrics
    return {k: law(k) for k in HOLDING}


def test_monte_carlo_claims_use_the_interval_not_the_point(tmp_path):
    # median paired ratio 0.9 (<= 1 as a point), but its interval reaches above 1: fails
    wide = [0.5, 0.6, 0.9, 1.2, 1.5]
    r = by_id(claims.write_claims(write_sweep(tmp_path / "w", _mc_table(wide),
                                              seeds=range(5))))
    row = r["smc_beats_csma"]
    assert row["method"].startswith("interval")
    assert row["holds"] == "no"
    assert "smc/csma = 0.9 [" in row["numbers"] and "(n=5)" in row["numbers"]
    lo, hi = stats.bootstrap_ci(np.array(wide), np.median)
    assert lo < 0.9 < 1.0 < hi
    tight = [0.5, 0.55, 0.6, 0.62, 0.7]
    r = by_id(claims.write_claims(write_sweep(tmp_path / "t", _mc_table(tight),
                                              seeds=range(5))))
    assert r["smc_beats_csma"]["holds"] == "yes"
    assert (tmp_path / "t" / "claims.md").is_file()


def test_readme_table_from_claims_md(tmp_path):
    claims.write_claims(write_sweep(tmp_path, HOLDING))
    text = claims.readme_table(tmp_path / "claims.md")
    lines = text.splitlines()
    assert lines[0] == "| claim | the paper | vmsctl | holds | cause |"
    assert len(lines) == 2 + len(claims.CLAIMS)
    assert lines[2].startswith("| `robust_beats_standard`: SMC (14)") and "| yes |" in lines[2]
    # the paper's own ratios beside ours: 0.07 / 1.56 = 0.0449 (Table 2)
    assert "ratios on Table 2: smc/standard 0.0449, smc/hydrodynamic 0.0467" in lines[2]
    assert "ratios on Table 2" not in lines[5]  # smc_energy: the paper gives no energy


def _cli(module, *args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", module, *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("module", ["benchmarks.sweep.claims", "benchmarks.sweep.stats"])
def test_cli_exit_2_on_a_missing_dir(tmp_path, module):
    r = _cli(module, str(tmp_path / "nowhere"))
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"vmsctl: error: {tmp_path / 'nowhere'}: no such directory (expected a Hydra sweep dir)"]


# ---------------------------------------------------------------------------- stats
def test_holm_by_hand():
    # sorted 0.01 x 3 = 0.03, 0.03 x 2 = 0.06, 0.04 x 1 = 0.04 -> running max 0.03, 0.06, 0.06
    assert stats.holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    out = stats.holm([0.5, np.nan, 0.2])  # NaN outside the family of two
    assert out[0] == pytest.approx(0.5) and np.isnan(out[1]) and out[2] == pytest.approx(0.4)
    assert stats.holm([0.6, 0.7]) == pytest.approx([1.0, 1.0])


def test_stats_and_pairwise_against_a_hand_computed_example(tmp_path):
    # A = 1, 2, 3, 4; B = 2 A; C = A + 10 (seeds 0..3)
    a = [1.0, 2.0, 3.0, 4.0]
    table = {"standard": lambda s: {"pos_mean_cm": a[s]},
             "csma": lambda s: {"pos_mean_cm": 2 * a[s]},
             "smc": lambda s: {"pos_mean_cm": a[s] + 10}}
    out = stats.write_stats(write_sweep(tmp_path, table, seeds=range(4)), figures=True,
                            metrics=("pos_mean_cm",))
    st = pd.read_csv(tmp_path / "stats.csv")
    assert list(st.columns) == list(stats.STATS_COLUMNS)
    s = st.set_index("law")
    assert s.loc["standard", "n"] == 4 and s.loc["standard", "mean"] == pytest.approx(2.5)
    assert s.loc["csma", "median"] == pytest.approx(5.0) and s.loc["smc", "mean"] == 12.5
    lo, hi = s.loc["standard", "ci_low"], s.loc["standard", "ci_high"]
    assert 1.0 <= lo < 2.5 < hi <= 4.0  # a percentile interval of the mean lies in the range
    assert (lo, hi) == pytest.approx(stats.bootstrap_ci(a))  # fixed random_state: same again
    pw = pd.read_csv(tmp_path / "pairwise.csv")
    assert list(pw.columns) == list(stats.PAIRWISE_COLUMNS)
    p = pw.set_index(["law_a", "law_b"])
    # standard - csma = -1, -2, -3, -4: every rank negative, W = 0, exact two-sided
    # p = 2 / 2^4 = 0.125; effect = median(A / 2A) = 0.5
    row = p.loc[("standard", "csma")]
    assert row["statistic"] == 0 and row["p"] == pytest.approx(0.125)
    assert row["effect"] == pytest.approx(0.5) and row["n"] == 4
    # all three pairs have p = 0.125 (every difference one-signed): Holm 0.375 for each
    assert list(p["p"]) == pytest.approx([0.125] * 3)
    assert list(p["p_holm"]) == pytest.approx([0.375] * 3)
    assert p.loc[("csma", "smc"), "effect"] == pytest.approx(np.median(
        [2 * x / (x + 10) for x in a]))
    assert (tmp_path / "stats.png").stat().st_size > 5000
    assert "ci_low" in (tmp_path / "stats.md").read_text()
    assert set(out) == {"stats", "pairwise"}


def test_stats_counts_runs_that_did_not_finish(tmp_path):
    root = write_sweep(tmp_path, {"standard": lambda s: {"pos_mean_cm": 1.0 + s},
                                  "csma": lambda s: {"pos_mean_cm": 0.5 + s}}, seeds=range(3))
    write_job(root, 10, "csma", {"status": "diverged", "pos_mean_cm": None}, seed=3)
    st = stats.write_stats(root, figures=False, metrics=("pos_mean_cm",))["stats"]
    row = st.set_index("law").loc["csma"]
    assert row["n"] == 3 and row["not_ok"] == 1 and row["mean"] == pytest.approx(1.5)


# ---------------------------------------------------------------------------- end to end
def test_a_real_short_table2_sweep_writes_claims(tmp_path):
    env = dict(os.environ, PYTHONWARNINGS=pythonwarnings(), MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-m", "benchmarks.run", "-m", "experiment=table2",
                        "scenario=short", "scenario.duration=0.3", "scenario.transient=0.1",
                        "quiet=true", f"hydra.sweep.dir={tmp_path}"], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    df = pd.read_csv(tmp_path / "claims.csv", keep_default_na=False)
    assert list(df["id"]) == [c.id for c in claims.CLAIMS]
    assert set(df["holds"]) <= {"yes", "no"} and set(df["plant"]) == {"aiauv"}
    assert all(df["numbers"].str.len() > 0)
    assert "claims:" in r.stdout
    assert (tmp_path / "claims.md").is_file()


# ---------------------------------------------------------------------------- cross-plant page
def test_cross_plant_cells_cover_the_matrix():
    from benchmarks.sweep import cross_plant

    cells = cross_plant.cells(short=True)
    assert [(p, f) for p, f, _ in cells] == [(p, f) for p in ("aiauv", "uvms", "space")
                                             for f in ("f0", "f")]
    ov = {(p, f): o for p, f, o in cells}
    assert "scenario=uvms_short" in ov[("uvms", "f")]
    assert "controller.gain_set=uvms,tuned" in ov[("uvms", "f0")]
    assert "disturbance=none" in ov[("space", "f0")]
    assert not any(o.startswith("disturbance") for o in ov[("space", "f")])
    assert "scenario=paper" in cross_plant.cells(short=False)[0][2]


def test_cross_plant_page_from_cells(tmp_path):
    from benchmarks.sweep import cross_plant

    num = 0
    for plant in ("aiauv", "uvms"):
        for f in ("f0", "f"):
            d = tmp_path / plant / f
            for gs in ("paper", "tuned"):
                for law, m in HOLDING.items():
                    m = dict(m)
                    if plant == "uvms" and gs == "tuned" and law == "smc" and f == "f":
                        m.update(pos_mean_cm=2.0, saturated_fraction_joints=0.3)
                    write_job(d, num, law, m, plant=plant,
                              overrides=(f"controller.gain_set={gs}",))
                    num += 1
            claims.write_claims(d)
    page = tmp_path / "results.md"
    text = cross_plant.write_page(tmp_path, page, "python -m benchmarks.cross_plant --short",
                                  refresh=False)
    assert page.read_text() == text
    m = cross_plant.matrix(cross_plant.load_cells(tmp_path))
    assert list(m["claim"]) == [f"`{c.id}`" for c in claims.CLAIMS]
    assert len(m.columns) == 1 + 3 * 2 * 2
    col = cross_plant.column_label("uvms", "tuned", "f")
    assert m.set_index("claim").loc["`smc_beats_csma`", col] == "**no**"
    assert m.set_index("claim").loc["`smc_beats_csma`", cross_plant.column_label(
        "uvms", "plant", "f")] == "yes"
    assert set(m[cross_plant.column_label("space", "plant", "f0")]) == {""}  # not run
    assert "smc: joints saturated 30 % of the run" in text
    assert "**uvms, tuned gains, scenario's f**, `smc_beats_csma` (no)" in text


def test_stats_group_by_a_swept_cell_and_pair_within_it(tmp_path):
    # robustness cells with repeats: disturbance.value swept beside the seed
    num = 0
    for dv in ("0.0", "1.0"):
        for law, k in (("standard", 1.0), ("csma", 0.1)):
            for s in range(3):
                write_job(tmp_path, num, law, {"pos_mean_cm": k * (1 + s) * (1 + float(dv))},
                          seed=s, overrides=(f"disturbance.value={dv}",))
                num += 1
    out = stats.write_stats(tmp_path, figures=False, metrics=("pos_mean_cm",))
    st, pw = out["stats"], out["pairwise"]
    assert list(st.columns) == ["disturbance.value", *stats.STATS_COLUMNS]
    cell = st.set_index(["disturbance.value", "law"])
    assert cell.loc[("1.0", "standard"), "mean"] == pytest.approx(4.0)  # 2 x (1 + 2 + 3) / 3
    assert cell.loc[("0.0", "csma"), "median"] == pytest.approx(0.2)
    assert len(pw) == 2 and list(pw["effect"]) == pytest.approx([10.0, 10.0])
    assert list(pw["n"]) == [3, 3]
    assert list(pw["p_holm"]) == pytest.approx(list(pw["p"]))  # one pair per cell: no change
