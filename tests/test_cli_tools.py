"""The command-line tools beyond run/regress, each run as a user runs it (issue 27 item 7):
``benchmarks.gate.baseline``, ``benchmarks.sweep.compare``, ``benchmarks.tune.report`` and
``benchmarks.perf.measure`` (a short report, its keys asserted)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
from cli_env import warnings_env
from figcheck import png_colours

ROOT = Path(__file__).resolve().parent.parent
BASELINES = ROOT / "benchmarks" / "baselines"


def _cli(module: str, *args: str, timeout: int = 600) -> subprocess.CompletedProcess:
    import os

    return subprocess.run([sys.executable, "-m", module, *args], cwd=ROOT,
                          env=warnings_env(dict(os.environ)), capture_output=True, text=True,
                          timeout=timeout)


def _fake_sweep(root: Path, laws: list[str]) -> Path:
    """A sweep dir of finished jobs (what benchmarks.run leaves), without running them: each
    job's .hydra files, metrics.json (with provenance) and a time series."""
    import yaml

    for i, law in enumerate(laws):
        d = root / str(i)
        (d / ".hydra").mkdir(parents=True)
        cfg = {"controller": {"name": law}, "model_error": {"name": "paper"},
               "disturbance": {"name": "paper"}, "scenario": {"name": "short", "transient": 0.1},
               "plant": {"name": "aiauv"}}
        (d / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
        (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"controller={law}"]))
        m = {"controller": law, "status": "ok", "pos_mean_cm": 1.0 + i, "pos_max_cm": 2.0 + i,
             "pos_std_mm": 0.5, "ori_mean": 0.01, "ori_max": 0.02, "ori_std": 0.001,
             "energy_thrusters": 100.0 * (i + 1), "energy_joints": 10.0, "pos_rate": 1.0,
             "total_variation_thrusters": 5.0, "total_variation_joints": 1.0,
             "saturated_fraction_thrusters": 0.0, "wall_time": 1.0,
             "controller_evaluations": 1000, "warnings": [], "overrides": [f"controller={law}"],
             "provenance": {"config_sha256": f"{i:064x}", "config": cfg}}
        (d / "metrics.json").write_text(json.dumps(m))
        t = [0.0, 0.1, 0.2, 0.3]
        pd.DataFrame({"t": t, "ee_pos_err": [0.02, 0.01 * (1 + i), 0.01 * (1 + i), 0.01],
                      "ee_ori_err": [0.01] * 4, "base_pos_err": [0.01] * 4,
                      "base_ori_err": [0.01] * 4, "thrust_l1": [1.0, 2.0, 2.0, 1.0],
                      "torque_l1": [0.1] * 4, "n_saturated": [0, 0, 1, 0]}).to_csv(
            d / "timeseries.csv.gz", index=False)
    return root


def test_baseline_promotes_a_sweeps_table(tmp_path):
    sweep = _fake_sweep(tmp_path / "sweep", ["standard", "csma"])
    (sweep / "table2.csv").write_bytes((BASELINES / "table2_short.csv").read_bytes())
    r = _cli("benchmarks.gate.baseline", str(sweep), "--name", "mine", "--out-dir",
             str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr[-2000:]
    assert (tmp_path / "out" / "mine.csv").read_bytes() == (sweep / "table2.csv").read_bytes()
    meta = json.loads((tmp_path / "out" / "mine.meta.json").read_text())
    jobs = {j["job"]: j for j in meta["jobs"]}
    assert sorted(jobs) == ["0", "1"]
    assert jobs["1"]["controller"] == "csma" and jobs["1"]["config_hash"] == f"{1:064x}"
    r = _cli("benchmarks.gate.baseline", str(tmp_path / "nowhere"), "--out-dir", str(tmp_path))
    assert r.returncode != 0 and "no table2.csv" in r.stderr


def test_compare_writes_its_table_and_figure(tmp_path):
    sweep = _fake_sweep(tmp_path, ["csma", "osc", "tpik"])
    r = _cli("benchmarks.sweep.compare", str(sweep))
    assert r.returncode == 0, r.stderr[-2000:]
    df = pd.read_csv(sweep / "baselines.csv")
    assert list(df.controller) == ["csma", "osc", "tpik"]  # Table 1's law first
    assert list(df.pos_mean_cm) == [1.0, 2.0, 3.0]
    assert list(df.energy_thrusters) == [100.0, 200.0, 300.0]
    # the RMS of the recorded ee errors after the transient (t >= 0.1): csma 0.01 m = 1 cm
    assert math.isclose(df.rms_ee_pos_cm[0], 1.0, rel_tol=1e-9)
    md = (sweep / "baselines.md").read_text()
    assert all(f"| {law}" in md for law in df.controller)
    png_colours(sweep / "error_energy.png", ["C0", "C1", "C2"], min_pixels=20)


def test_tune_report_prints_the_tuned_sets():
    dirs = [str(ROOT / "benchmarks" / "tuned" / d) for d in ("aiauv-csma", "uvms-csma")]
    r = _cli("benchmarks.tune.report", *dirs)
    assert r.returncode == 0, r.stderr[-2000:]
    lines = r.stdout.strip().splitlines()
    assert lines[0].startswith("| plant | law | gains | values |")
    cells = [[c.strip() for c in ln.split("|")[1:-1]] for ln in lines[2:]]
    # per plant the composed set and the tuned one, side by side
    assert [(c[0], c[1], c[2]) for c in cells] == [
        ("aiauv", "(16) CSMA", "paper"), ("aiauv", "(16) CSMA", "tuned"),
        ("uvms", "(16) CSMA", "uvms"), ("uvms", "(16) CSMA", "tuned")]
    assert cells[1][3] == "kp 3, kd 3, ks 5"  # benchmarks/tuned/aiauv-csma/best.yaml
    assert cells[3][3].startswith("kp 18.3") and cells[3][8] == "yes"
    r = _cli("benchmarks.tune.report", "/nonexistent")
    assert r.returncode == 2 and r.stderr.startswith("vmsctl: error: ConfigError: DIR=")


def test_perf_short_report_has_its_keys(tmp_path):
    out = tmp_path / "perf.json"
    r = _cli("benchmarks.perf.measure", "--laws-only", "--laws", "standard,csma", "--rtf-duration",
             "0.2", "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    rep = json.loads(out.read_text())
    assert json.loads(r.stdout) == rep
    rows = {row["law"]: row for row in rep["laws"]}
    assert sorted(rows) == ["csma", "standard"]
    for row in rows.values():
        assert {"rtf_callback", "eval_us", "callback"} <= set(row)
        assert row["rtf_callback"] > 0 and row["eval_us"] > 0
        assert row["callback"] == "compiled"
