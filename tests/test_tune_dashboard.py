"""A tuning study seen from outside (issue 29, items 1 and 6): its report.html, and its Optuna
journal opened the way optuna-dashboard opens a journal file.

optuna-dashboard (``optuna_dashboard/_storage_url.py``, 0.21) opens a path that is a file as
``JournalStorage(JournalFileBackend(file_path=path))`` (Optuna 4.0+'s names; Optuna 5.1's
``help(optuna.storages.journal.JournalFileBackend)``: ``(file_path, lock_obj=None)``). The test
opens ``study.journal`` so, reads the study back (its trials equal ``trials.csv``, its best
equals ``best.yaml``), and, where optuna-dashboard is installed (the ``test`` extra has it),
serves it with the real ``optuna-dashboard`` command on 127.0.0.1 and reads its JSON API.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import optuna
import pandas as pd
import pytest
import yaml
from cli_env import pythonwarnings
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend

ROOT = Path(__file__).resolve().parent.parent
TINY = ["controller=csma", "scenario=short", "scenario.duration=0.5", "scenario.transient=0.2",
        "tune.n_trials=2", "tune.startup_trials=2"]


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("dash") / "study"
    r = subprocess.run([sys.executable, "-m", "benchmarks.tune", *TINY, f"tune.dir={out}"],
                       cwd=ROOT, capture_output=True, text=True, timeout=600,
                       env=dict(os.environ, PYTHONWARNINGS=pythonwarnings(), MPLBACKEND="Agg"))
    assert r.returncode == 0, r.stderr[-3000:]
    assert f"wrote {out}/report.html" in r.stdout
    return out


def test_the_study_writes_its_report(study_dir):
    html = (study_dir / "report.html").read_text()
    trials = pd.read_csv(study_dir / "trials.csv")
    assert len(trials) == 2
    body = html.split('id="t-trials-csv"', 1)[1].split("<tbody>", 1)[1].split("</tbody>")[0]
    assert body.count("<tr") == 2
    assert html.count('src="data:image/png;base64,') == 2  # objective.png, pareto.png
    assert "Best gains (best.yaml)" in html
    assert (f"python -m benchmarks.tune controller=csma scenario=short scenario.duration=0.5 "
            f"scenario.transient=0.2 tune.dir={study_dir} tune.n_trials=2") in html


def test_the_journal_opens_as_optuna_dashboard_opens_it(study_dir):
    storage = JournalStorage(JournalFileBackend(file_path=str(study_dir / "study.journal")))
    (summary,) = optuna.get_all_study_summaries(storage)
    best = yaml.safe_load((study_dir / "best.yaml").read_text())
    assert summary.study_name == best["study"]["name"] == "aiauv-csma-short"
    study = optuna.load_study(study_name=summary.study_name, storage=storage)
    trials = pd.read_csv(study_dir / "trials.csv")
    assert [t.state.name for t in study.trials] == list(trials["state"]) == ["COMPLETE"] * 2
    assert [t.value for t in study.trials] == pytest.approx(list(trials["objective"]))
    assert study.best_trial.number == best["trial"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dashboard_command() -> str | None:
    here = Path(sys.executable).with_name("optuna-dashboard")
    return str(here) if here.is_file() else shutil.which("optuna-dashboard")


def _get(url: str, deadline: float):
    while True:
        try:
            with urllib.request.urlopen(url, timeout=5) as resp:
                return json.loads(resp.read())
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.5)


@pytest.mark.skipif(_dashboard_command() is None,
                    reason="optuna-dashboard is not installed (pip install -e '.[dashboard]')")
def test_optuna_dashboard_serves_the_study(study_dir, tmp_path):
    port = _free_port()
    log = open(tmp_path / "dashboard.log", "w")  # noqa: SIM115 - closed below
    proc = subprocess.Popen([_dashboard_command(), str(study_dir / "study.journal"), "--host",
                             "127.0.0.1", "--port", str(port), "--server", "wsgiref"],
                            stdout=log, stderr=subprocess.STDOUT)
    try:
        base = f"http://127.0.0.1:{port}/api/studies"
        listing = _get(base, time.monotonic() + 90)
        (s,) = listing["study_summaries"]
        assert s["study_name"] == "aiauv-csma-short"
        detail = _get(f"{base}/{s['study_id']}", time.monotonic() + 30)
        assert len(detail["trials"]) == 2
        best = yaml.safe_load((study_dir / "best.yaml").read_text())
        assert [t["number"] for t in detail["best_trials"]] == [best["trial"]]
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        log.close()
