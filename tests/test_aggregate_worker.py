"""benchmarks.aggregate_worker: the Table 2 sweep's tables and figures written by a worker
forked at the sweep's start are the files the serial aggregation writes, and every way the
worker can fail ends with every file written by the sweep's own process (issue 17)."""

from __future__ import annotations

import json
import os
import pickle
import re
import signal
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from omegaconf import OmegaConf

import benchmarks.aggregate as agg
from benchmarks.aggregate_worker import ENV, AggregationWorker

LAWS = ("standard", "smc", "csma")
TABLES = ("table2.csv", "table2.md", "table2.tex")


def _job(root: Path, num: int, law: str, pos: float) -> Path:
    d = root / str(num)
    (d / ".hydra").mkdir(parents=True)
    cfg = {"controller": {"name": law}, "model_error": {"name": "paper"},
           "disturbance": {"name": "paper"}, "scenario": {"transient": 0.5}}
    (d / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    (d / ".hydra" / "hydra.yaml").write_text(yaml.safe_dump({"hydra": {"job": {"num": num}}}))
    (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(
        [f"controller={law}", "experiment=table2", "scenario.duration=2"]))
    _metrics(d, law, pos)
    t = np.round(np.arange(0.0, 2.0, 0.01), 2)
    decay = np.exp(-(1.0 + num) * t)
    cols = {"t": t, "thrust_l1": 10 + np.sin(t + num), "torque_l1": 3 + np.cos(t * num)}
    for i, (col, _, _) in enumerate(agg.FIG1_PANELS):
        cols[col] = 0.1 * (i + 1) * decay + 1e-4
    cols["joint_inactive_err_l1"] = 0.0 * t  # no positive value: a linear panel
    pd.DataFrame(cols).to_csv(d / "timeseries.csv.gz", index=False)
    return d


def _metrics(d: Path, law: str, pos: float) -> None:
    m = {"controller": law, "status": "ok", "pos_mean_cm": pos, "pos_max_cm": 2 * pos,
         "energy_thrusters": 100.0 * pos, "energy_joints": 5.0 + pos,
         "warnings": [f"sliding condition violated ({law})"] if law == "smc" else []}
    tmp = d / ".metrics.json.tmp"
    tmp.write_text(json.dumps(m))
    os.replace(tmp, d / "metrics.json")  # as run.write_atomic: a new inode


@pytest.fixture
def sweep(tmp_path):
    root = tmp_path / "sweep"
    dirs = [_job(root, i, law, 1.0 + i) for i, law in enumerate(LAWS)]
    return root, dirs


def _outputs(root: Path, figures: bool = True) -> dict[str, bytes]:
    names = TABLES + (agg.FIGURE_FILES if figures else ())
    return {n: (root / n).read_bytes() for n in names}


def _remove_outputs(root: Path) -> None:
    for n in TABLES + agg.FIGURE_FILES:
        (root / n).unlink(missing_ok=True)


def _same_files(a: dict[str, bytes], b: dict[str, bytes]) -> None:
    assert a.keys() == b.keys()
    for name in a:
        x, y = a[name], b[name]
        if name.endswith(".pdf"):  # the PDFs carry their creation time
            x, y = (re.sub(rb"/CreationDate \(D:[^)]*\)", b"", v) for v in (x, y))
        assert x == y, name


def _serial(root: Path, capsys, figures: bool = True) -> tuple[dict[str, bytes], str]:
    _remove_outputs(root)
    capsys.readouterr()
    agg.aggregate(root, figures=figures)
    return _outputs(root, figures), capsys.readouterr().out


def _config(root: Path, job: Path | None = None) -> OmegaConf:
    return OmegaConf.create({"hydra": {"sweep": {"dir": str(root)},
                                       "runtime": {"output_dir": str(job or root)}}})


def test_the_workers_files_and_text_are_the_serial_aggregations(sweep, capsys):
    root, dirs = sweep
    worker = AggregationWorker.start()
    assert worker is not None
    for d in dirs:
        worker.job_done(d)
    text = worker.aggregate(root)
    assert text is not None, capsys.readouterr().err
    assert "| vmsctl" in text and "sliding condition violated (smc)" in text
    with pytest.raises(ChildProcessError):  # reaped
        os.waitpid(worker.pid, os.WNOHANG)
    ours = _outputs(root)
    serial, printed = _serial(root, capsys)
    _same_files(ours, serial)
    assert text == printed


def test_a_job_written_again_after_its_notice_is_read_again(sweep, capsys):
    root, dirs = sweep
    worker = AggregationWorker.start()
    for d in dirs:
        worker.job_done(d)
    worker.job_done(root / "no-such-job")  # a prefetch that fails costs nothing
    _metrics(dirs[1], "smc", 42.5)  # e.g. a resumed job re-run after the notice
    assert worker.aggregate(root, figures=False) is not None
    df = pd.read_csv(root / "table2.csv")
    assert df[(df.source == "vmsctl") & (df.controller == "smc")].pos_mean_cm.item() == 42.5
    ours = _outputs(root, figures=False)
    _same_files(ours, _serial(root, capsys, figures=False)[0])


def test_a_killed_worker_leaves_the_files_to_the_sweep(sweep, capsys):
    root, dirs = sweep
    cb = agg.AggregateCallback(figures=False)
    cb.on_multirun_start(_config(root))
    assert cb._worker is not None
    cb.on_job_end(_config(root, dirs[0]), job_return=None)
    os.kill(cb._worker.pid, signal.SIGKILL)
    for d in dirs[1:]:
        cb.on_job_end(_config(root, d), job_return=None)  # EPIPE: ignored
    capsys.readouterr()
    cb.on_multirun_end(_config(root))
    out, err = capsys.readouterr()
    assert "vmsctl: the aggregation worker failed" in err and "| vmsctl" in out
    ours = _outputs(root, figures=False)
    _same_files(ours, _serial(root, capsys, figures=False)[0])


def test_an_error_in_the_worker_is_one_line_and_the_sweep_writes_the_files(sweep, capsys,
                                                                          monkeypatch):
    root, _ = sweep

    def broken(self, path, parse, fresh=True):  # only the worker reads through a cache
        raise RuntimeError("cache broke")

    monkeypatch.setattr(agg.FileCache, "get", broken)
    cb = agg.AggregateCallback(figures=False)
    cb.on_multirun_start(_config(root))
    capsys.readouterr()
    cb.on_multirun_end(_config(root))
    out, err = capsys.readouterr()
    assert "aggregation worker failed (RuntimeError: cache broke)" in err
    assert "| vmsctl" in out
    assert all((root / n).stat().st_size > 0 for n in TABLES)


def test_a_failed_figure_child_is_drawn_by_its_parent(sweep, capfd, monkeypatch):
    root, _ = sweep
    jobs = agg.load_jobs(root)
    me, real = os.getpid(), agg._energy_fig

    def energy_here_only(*a, **kw):
        if os.getpid() != me:
            raise RuntimeError("child broke")
        return real(*a, **kw)

    monkeypatch.setattr(agg, "_energy_fig", energy_here_only)
    capfd.readouterr()
    agg.write_figures(jobs, root, parallel=True)
    assert "energy.png in a child process failed" in capfd.readouterr().err
    ours = {n: (root / n).read_bytes() for n in agg.FIGURE_FILES}
    agg.write_figures(jobs, root)  # serial
    _same_files(ours, {n: (root / n).read_bytes() for n in agg.FIGURE_FILES})


def test_a_worker_without_answer_in_time_is_stopped(sweep, capsys):
    root, dirs = sweep
    worker = AggregationWorker.start()
    assert worker.aggregate(root, timeout=0.01) is None
    assert "no answer within 0.01 s" in capsys.readouterr().err
    with pytest.raises(ChildProcessError):  # killed and reaped
        os.waitpid(worker.pid, os.WNOHANG)


def test_no_worker_where_switched_off_or_unsafe(monkeypatch):
    monkeypatch.setenv(ENV, "0")
    assert AggregationWorker.start() is None
    monkeypatch.delenv(ENV)
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:  # another thread runs: no fork
        assert AggregationWorker.start() is None
    finally:
        stop.set()
        t.join()


def test_the_callback_pickles_without_its_worker(sweep):
    root, _ = sweep
    cb = agg.AggregateCallback(figures=False)
    cb.on_multirun_start(_config(root))
    try:
        clone = pickle.loads(pickle.dumps(cb))  # as joblib/submitit send it to their workers
        assert clone._worker is None and clone.figures is False
        clone.on_job_end(_config(root), job_return=None)  # nothing to tell
        assert cb._worker is not None
    finally:
        cb._worker._close()


def test_prepared_figures_are_the_ones_drawn(sweep):
    root, _ = sweep
    jobs = agg.load_jobs(root)
    agg.prepare_figures()
    made = {k: [f for f, _ in v] for k, v in agg._READY.items()}
    assert len(made) == 2 and all(len(v) == 1 for v in made.values())
    fig1_key = agg._layout_key(*agg._panels_layout(len(agg.FIG1_PANELS), 2, 2.8))
    assert len(made[fig1_key][0].axes[0].yaxis.minorTicks) == 48  # ticks made ahead
    labels, jts = agg._labels(jobs), agg._timeseries(jobs)
    fig1 = agg._fig1(jts, labels, "", agg._transient(jobs))
    fig2 = agg._fig2(jts, labels, "", agg._transient(jobs))
    assert fig1 is made[fig1_key][0] and fig2 in [f for v in made.values() for f in v]
    assert not any(agg._READY.values())  # each used once; the next draw makes its own
    import matplotlib.pyplot as plt

    plt.close(fig1)
    plt.close(fig2)
