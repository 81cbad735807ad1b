"""benchmarks.sweep.worker: the Table 2 sweep's tables and figures written by a worker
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

import benchmarks.sweep.aggregate as agg
import benchmarks.sweep.figures as figs
from benchmarks.sweep.worker import ENV, PLAN_WAIT_ENV, AggregationWorker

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
    for i, (col, _, _) in enumerate(figs.FIG1_PANELS):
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
    names = TABLES + (figs.FIGURE_FILES if figures else ())
    return {n: (root / n).read_bytes() for n in names}


def _remove_outputs(root: Path) -> None:
    for n in TABLES + figs.FIGURE_FILES:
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
    worker = AggregationWorker.start(write=agg.write_aggregate)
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
    worker = AggregationWorker.start(write=agg.write_aggregate)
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
    me, real = os.getpid(), figs._energy_fig

    def energy_here_only(*a, **kw):
        if os.getpid() != me:
            raise RuntimeError("child broke")
        return real(*a, **kw)

    monkeypatch.setattr(figs, "_energy_fig", energy_here_only)
    capfd.readouterr()
    figs.write_figures(jobs, root, parallel=True)
    assert "energy.png in a child process failed" in capfd.readouterr().err
    ours = {n: (root / n).read_bytes() for n in figs.FIGURE_FILES}
    figs.write_figures(jobs, root)  # serial
    _same_files(ours, {n: (root / n).read_bytes() for n in figs.FIGURE_FILES})


def test_a_worker_without_answer_in_time_is_stopped(sweep, capsys):
    root, dirs = sweep
    worker = AggregationWorker.start(write=agg.write_aggregate)
    assert worker.aggregate(root, timeout=0.01) is None
    assert "no answer within 0.01 s" in capsys.readouterr().err
    with pytest.raises(ChildProcessError):  # killed and reaped
        os.waitpid(worker.pid, os.WNOHANG)


def test_no_worker_where_switched_off_or_unsafe(monkeypatch):
    monkeypatch.setenv(ENV, "0")
    assert AggregationWorker.start(write=agg.write_aggregate) is None
    monkeypatch.delenv(ENV)
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:  # another thread runs: no fork
        assert AggregationWorker.start(write=agg.write_aggregate) is None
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
    figs.prepare_figures()
    made = {k: [f for f, _ in v] for k, v in figs._READY.items()}
    assert len(made) == 2 and all(len(v) == 1 for v in made.values())
    fig1_key = figs._layout_key(*figs._panels_layout(len(figs.FIG1_PANELS), 2, 2.8))
    assert len(made[fig1_key][0].axes[0].yaxis.minorTicks) == 48  # ticks made ahead
    labels, jts = figs._labels(jobs), figs._timeseries(jobs)
    fig1 = figs._fig1(jts, labels, "", figs._transient(jobs))
    fig2 = figs._fig2(jts, labels, "", figs._transient(jobs))
    assert fig1 is made[fig1_key][0] and fig2 in [f for v in made.values() for f in v]
    assert not any(figs._READY.values())  # each used once; the next draw makes its own
    import matplotlib.pyplot as plt

    plt.close(fig1)
    plt.close(fig2)


# ------------------------------------------------------------------ layouts planned ahead
def _inside_job(root: Path, num: int) -> Path:
    """A csma job whose every series lies inside job 0's and job 1's (the planned limits
    hold), energies below theirs."""
    d = _job(root, num, "csma", 0.5)
    df = pd.read_csv(d / "timeseries.csv.gz")
    ref = [pd.read_csv(root / str(k) / "timeseries.csv.gz") for k in (0, 1)]
    for col in df.columns.drop("t"):
        lo, hi = min(r[col].min() for r in ref), max(r[col].max() for r in ref)
        df[col] = lo + 0.5 * (hi - lo) * (df[col] - df[col].min()) / max(np.ptp(df[col]), 1e-12)
    df.to_csv(d / "timeseries.csv.gz", index=False)
    return d


def _plan_then_finish(root: Path, last: Path) -> dict:
    """draw_ahead as the worker runs it at the last job's start (its metrics and time series
    not there yet), then the job's files back."""
    hidden = {n: (last / n).read_bytes() for n in ("metrics.json", "timeseries.csv.gz")}
    for n in hidden:
        (last / n).unlink()
    figs.prepare_figures()
    cache = agg.FileCache()
    ahead = figs.draw_ahead(root, last, cache)
    for n, data in hidden.items():
        (last / n).write_bytes(data)
    return ahead


def _planned(root: Path, ahead: dict) -> dict[str, bool]:
    import matplotlib.pyplot as plt

    made = figs._Figures(figs._figure_inputs(agg.load_jobs(root)), root, ahead)
    out = {name: made.planned(name) for name in ("fig1", "fig2", "energy")}
    made.close()
    plt.close("all")
    return out


def test_layouts_planned_ahead_give_the_serial_files(tmp_path, capsys):
    root = tmp_path / "sweep"
    for i, law in enumerate(("standard", "smc")):
        _job(root, i, law, 1.0 + i)
    last = _inside_job(root, 2)
    ahead = _plan_then_finish(root, last)
    assert set(ahead) == {"fig1", "fig2", "energy"}
    assert set(ahead["fig1"].bboxes) == {"png", "pdf"} and set(ahead["energy"].bboxes) == {"png"}
    assert _planned(root, ahead) == {"fig1": True, "fig2": True, "energy": True}
    figs.write_figures(agg.load_jobs(root), root, parallel=True, ahead=ahead)
    ours = {n: (root / n).read_bytes() for n in figs.FIGURE_FILES}
    serial, _ = _serial(root, capsys)
    _same_files(ours, {n: serial[n] for n in figs.FIGURE_FILES})


def test_a_last_job_beyond_the_planned_limits_is_laid_out_again(sweep, capsys):
    root, dirs = sweep  # the last job (csma) decays fastest: Fig. 1's lower limits move
    ahead = _plan_then_finish(root, dirs[-1])
    planned = _planned(root, ahead)
    assert planned["fig1"] is False and planned["energy"] is False  # its energy is the largest
    figs.write_figures(agg.load_jobs(root), root, parallel=True, ahead=ahead)
    ours = {n: (root / n).read_bytes() for n in figs.FIGURE_FILES}
    serial, _ = _serial(root, capsys)
    _same_files(ours, {n: serial[n] for n in figs.FIGURE_FILES})


def test_a_planned_crop_box_is_the_one_savefig_finds(sweep):
    import io

    import matplotlib.pyplot as plt

    from benchmarks.sweep import figure_layout

    jobs = agg.load_jobs(sweep[0])
    inputs = figs._figure_inputs(jobs)
    fig = figs._build("fig1", *inputs)
    layout = figure_layout.plan(fig, figs._PANELS_RECT, ("png", "pdf"))
    again = figs._build("fig1", *inputs)
    assert figure_layout.apply(again, layout) == layout.bboxes
    for fmt in ("png", "pdf"):
        tight, given = io.BytesIO(), io.BytesIO()
        figure_layout.save(fig, tight, fmt)
        figure_layout.save(again, given, fmt, layout.bboxes[fmt])
        if fmt == "png":
            assert tight.getvalue() == given.getvalue()
        else:
            _same_files({"f.pdf": tight.getvalue()}, {"f.pdf": given.getvalue()})
    other = figs._build("fig1", *figs._figure_inputs(jobs[:-1]))  # a legend entry fewer
    assert figure_layout.apply(other, layout) is None
    plt.close("all")


@pytest.mark.parametrize(("wait", "trace"), [
    ("120", "layouts ahead: fig1, fig2, energy ("),  # these jobs take no time: wait for it
    ("0", "layouts ahead: none (0.00 s CPU), stopped after")])  # the end does not wait
def test_the_callback_plans_at_the_last_jobs_start(sweep, capfd, monkeypatch, wait, trace):
    root, dirs = sweep
    monkeypatch.setenv("VMSCTL_AGGREGATE_TRACE", "1")
    monkeypatch.setenv(PLAN_WAIT_ENV, wait)
    sweeper = {"_target_": "hydra._internal.core_plugins.basic_sweeper.BasicSweeper",
               "params": {"controller": ",".join(LAWS)}}

    def config(job=None, num=None):
        c = _config(root, job)
        c.hydra.sweeper = sweeper
        c.hydra.overrides = {"task": ["experiment=table2"]}
        c.hydra.job = {"num": num}
        return c

    cb = agg.AggregateCallback()
    cb.on_multirun_start(config())
    assert cb._last_job == len(LAWS) - 1
    for i, d in enumerate(dirs):  # (the files are there at the start: the plan leaves the
        cb.on_job_start(config(d, i))  # pending job's lines empty all the same)
        cb.on_job_end(config(d, i), job_return=None)
    capfd.readouterr()
    cb.on_multirun_end(config())
    out, err = capfd.readouterr()
    assert trace in err and "| vmsctl" in out
    ours = _outputs(root)
    _same_files(ours, _serial(root, capfd)[0])


def test_expected_jobs_of_the_basic_sweeper():
    basic = "hydra._internal.core_plugins.basic_sweeper.BasicSweeper"

    def conf(target, params, task):
        return OmegaConf.create({"hydra": {"sweeper": {"_target_": target, "params": params},
                                           "overrides": {"task": task}}})

    assert agg.expected_jobs(conf(basic, {"controller": "a,b,c,d"}, ["x=1"])) == 4
    assert agg.expected_jobs(conf(basic, {"controller": "a,b"}, ["x=1,2,3", "y=[1,2]"])) == 6
    assert agg.expected_jobs(conf(basic, None, ["x=range(0,5)"])) == 5
    assert agg.expected_jobs(conf("hydra_plugins.other.Sweeper", {"a": "1,2"}, [])) is None
    assert agg.expected_jobs(conf(basic, {}, ["x=glob(*)"])) is None  # needs Hydra's loader
