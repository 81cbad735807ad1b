"""All runs in one SQL table (issue 29, item 4): vmsctl.jobs.results_db and
benchmarks.sweep.results.

- rows of several writers at once (processes, and a joblib sweep) are all there, none torn;
- two sweeps into one ``results.dir`` answer one SQL query; ``vmsctl.jobs.results_db.results()``
  returns every run; the CLI prints a table, a bad query is one line and exit 2;
- a failed run's row (NULL metrics) and an ok run's row form one table with typed columns;
- ``results.enabled=false`` writes nothing; a write that fails is a warning of the run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from cli_env import pythonwarnings

from benchmarks.sweep.results import record_row
from vmsctl.jobs import results_db

ROOT = Path(__file__).resolve().parent.parent
TINY = ["scenario=short", "scenario.duration=0.2", "scenario.transient=0.1", "quiet=true"]


def _metrics(i: int, status: str = "ok") -> dict:
    nan = float("nan")
    return {"controller": "csma", "status": status,
            "pos_mean_cm": float(i) if status == "ok" else nan, "energy_joints": 2.0 * i,
            "warnings": [f"warning {i}"] if i % 2 else [],
            "provenance": {"timestamp": f"2026-01-01T00:00:{i % 60:02d}+00:00",
                           "config_sha256": "c" * 64, "git": {"commit": "a" * 40,
                                                              "dirty": False}}}


_CONFIG = {"plant": {"name": "aiauv"}, "controller": {"name": "csma", "gain_set": "paper",
                                                      "kp": [3.0, 3.0]},
           "model_error": {"name": "paper"}, "disturbance": {"name": "paper", "value": 1.0},
           "scenario": {"name": "short", "duration": 0.2}, "sensing": {"name": "exact"},
           "seed": 0}


_WRITER = """
import sys
from pathlib import Path
from vmsctl.jobs import results_db
out, start, n = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
for i in range(start, start + n):
    m = {"controller": "csma", "status": "ok", "pos_mean_cm": float(i),
         "warnings": [f"warning {i}"] if i % 2 else [], "provenance": {}}
    cfg = {"controller": {"name": "csma"}, "disturbance": {"name": "paper", "value": float(i)}}
    row = results_db.run_row(m, cfg, ["controller=csma", f"disturbance.value={i}"],
                             out / "jobs" / str(i))
    results_db.write_run(out / "results", row)
"""


def _writers(out: Path, chunks: list[tuple[int, int]]) -> None:
    """One process per (start, n), all started before any is waited for."""
    procs = [subprocess.Popen([sys.executable, "-c", _WRITER, str(out), str(a), str(n)],
                              cwd=ROOT, stderr=subprocess.PIPE, text=True) for a, n in chunks]
    for p in procs:
        _, err = p.communicate(timeout=240)
        assert p.returncode == 0, err


def test_concurrent_writers_lose_no_row(tmp_path):
    """4 processes write 120 rows into one dataset at the same time, then 4 rewrite one job's
    row at once: every row is read back whole, and no temporary file is left."""
    _writers(tmp_path, [(k * 30, 30) for k in range(4)])
    _writers(tmp_path, [(7, 1)] * 4)  # the same job dir, 4 times at once: one row
    files = list((tmp_path / "results").iterdir())
    assert len(files) == 120 and all(f.suffix == ".parquet" for f in files), \
        sorted(f.name for f in files if f.suffix != ".parquet")
    df = results_db.query("SELECT * FROM runs ORDER BY pos_mean_cm", tmp_path / "results")
    assert list(df["pos_mean_cm"]) == [float(i) for i in range(120)]
    assert list(df["disturbance.value"]) == [float(i) for i in range(120)]
    assert df["run_id"].is_unique and df["job_dir"].is_unique
    assert list(df.loc[3, "warnings"]) == ["warning 3"] and len(df.loc[4, "warnings"]) == 0


def test_failed_and_ok_rows_form_one_typed_table(tmp_path):
    for i, status in ((1, "ok"), (2, "failed")):
        results_db.write_run(tmp_path, results_db.run_row(
            _metrics(i, status), _CONFIG, ["controller=csma"], tmp_path / f"job{i}"))
    con = results_db.connect(tmp_path)
    types = dict(con.execute("SELECT column_name, column_type FROM (DESCRIBE runs)").fetchall())
    con.close()
    assert types["pos_mean_cm"] == "DOUBLE" and types["warnings"] == "VARCHAR[]"
    assert types["seed"] == "BIGINT" and types["git_dirty"] == "BOOLEAN"
    df = results_db.query("SELECT status, pos_mean_cm, json_extract(config, '$.controller.kp')"
                          " AS kp FROM runs ORDER BY status DESC", tmp_path)
    assert list(df["status"]) == ["ok", "failed"]
    assert df["pos_mean_cm"].iloc[0] == 1.0 and pd.isna(df["pos_mean_cm"].iloc[1])
    assert json.loads(df["kp"].iloc[0]) == [3.0, 3.0]


def test_record_row_switch_and_failure_warning(tmp_path):
    m = _metrics(1)
    assert record_row(m, _CONFIG, [], tmp_path / "j", {"enabled": False, "dir": "res"},
                      tmp_path) is None
    assert not (tmp_path / "res").exists()
    blocker = tmp_path / "afile"
    blocker.write_text("not a dir")
    assert record_row(m, _CONFIG, [], tmp_path / "j", {"enabled": True, "dir": "afile"},
                      tmp_path) is None
    assert m["warnings"][-1].startswith("results: the row of ") and "afile" in m["warnings"][-1]
    # relative to the base dir; a second call for the same job with only_missing keeps the file
    f = record_row(m, _CONFIG, [], tmp_path / "j", {"dir": "res"}, tmp_path)
    assert f is not None and f.parent == tmp_path / "res"
    assert record_row(m, _CONFIG, [], tmp_path / "j", {"dir": "res"}, tmp_path,
                      only_missing=True) is None


def test_missing_dataset_is_one_line(tmp_path):
    with pytest.raises(results_db.ResultsError, match="is not a directory"):
        results_db.results(tmp_path / "nope")
    assert results_db.results(tmp_path).empty  # an empty dir: no runs yet


def _py(args, timeout=240, env=None, cwd=ROOT):
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, PYTHONWARNINGS=pythonwarnings(),
                                                    MPLBACKEND="Agg", **(env or {})))


def test_a_single_run_writes_into_results_beside_outputs(tmp_path):
    """The default ``results.dir``: ``results/`` in the command's working dir, beside Hydra's
    ``outputs/``; a single run has no sweep dir and no job number."""
    env = {k: v for k, v in os.environ.items() if k != results_db.DIR_ENV}
    env.update(PYTHONWARNINGS=pythonwarnings(), PYTHONPATH=os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    r = subprocess.run([sys.executable, "-m", "benchmarks.run", *TINY], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-3000:]
    (run_dir,) = [p.parent for p in (tmp_path / "outputs").rglob("metrics.json")]
    df = results_db.results(tmp_path / "results")
    assert len(df) == 1 and df["job_dir"].iloc[0] == str(run_dir.resolve())
    assert df["sweep_dir"].isna().all() and df["job_num"].isna().all()
    assert df["overrides"].iloc[0] == " ".join(TINY)


@pytest.fixture(scope="module")
def two_sweeps(tmp_path_factory):
    """A basic-launcher sweep (2 laws) and a joblib sweep (2 jobs at once) into one dataset."""
    tmp = tmp_path_factory.mktemp("sql")
    res = tmp / "results"
    a = _py(["-m", "benchmarks.run", "-m", "controller=standard,csma", *TINY,
             f"hydra.sweep.dir={tmp / 'a'}", f"results.dir={res}",
             "+hydra.callbacks.aggregate.figures=false"])
    assert a.returncode == 0, a.stderr[-3000:]
    b = _py(["-m", "benchmarks.run", "-m", "controller=smc", "seed=0,1", *TINY,
             "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", f"hydra.sweep.dir={tmp / 'b'}",
             "+hydra.callbacks.aggregate.figures=false"],
            env={results_db.DIR_ENV: str(res)})  # the env default of results.dir
    assert b.returncode == 0, b.stderr[-3000:]
    return tmp, res


def test_two_sweeps_answer_one_query(two_sweeps):
    tmp, res = two_sweeps
    assert len(list(res.glob("*.parquet"))) == 4
    df = results_db.query("SELECT sweep_dir, controller, count(*) AS n, "
                          "min(\"scenario.duration\") AS d FROM runs "
                          "GROUP BY ALL ORDER BY sweep_dir, controller", res)
    assert [(Path(s).name, c, n) for s, c, n in zip(df.sweep_dir, df.controller, df.n,
                                                   strict=True)] == [
        ("a", "csma", 1), ("a", "standard", 1), ("b", "smc", 2)]
    assert set(df["d"]) == {0.2}
    every = results_db.results(res)
    assert len(every) == 4 and set(every["status"]) == {"ok"}
    for _, r in every.iterrows():  # each row is its job's metrics.json
        m = json.loads((Path(r["job_dir"]) / "metrics.json").read_text())
        assert r["pos_mean_cm"] == pytest.approx(m["pos_mean_cm"], rel=1e-12)
        assert r["config_sha256"] == m["provenance"]["config_sha256"]
    assert sorted(every[every.controller == "smc"]["seed"]) == [0, 1]


def test_cli_prints_a_table_and_rejects_a_bad_query(two_sweeps):
    _, res = two_sweeps
    ok = _py(["-m", "benchmarks.results", "--dir", str(res),
              "SELECT controller, count(*) AS runs FROM runs GROUP BY controller "
              "ORDER BY controller"], timeout=120)
    assert ok.returncode == 0, ok.stderr
    lines = ok.stdout.splitlines()
    assert lines[0].split() == ["controller", "runs"] and lines[-1] == "(3 rows)"
    assert [ln.split() for ln in lines[2:5]] == [["csma", "1"], ["smc", "2"], ["standard", "1"]]
    bad = _py(["-m", "benchmarks.results", "--dir", str(res), "SELECT nosuchcol FROM runs"],
              timeout=120)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.count("\n") == 1 and bad.stderr.startswith("vmsctl: error: ")
    assert "nosuchcol" in bad.stderr
    gone = _py(["-m", "benchmarks.results", "--dir", str(res / "nope"), "SELECT 1"], timeout=120)
    assert gone.returncode == 2 and gone.stderr.count("\n") == 1
