"""The Slurm path: ``hydra/launcher=submitit_slurm`` on a real (local, single-node) cluster.

The cluster tests need ``sbatch`` on PATH and a node that ``sinfo`` shows idle or busy, as
``benchmarks/slurm/local_cluster.sh up`` leaves it (``.ci/run`` brings it up where it can: root,
apt-get reachable); elsewhere they skip with the reason. One sweep of four short jobs through
Slurm (1 s simulated each) covers: two jobs that finish (their metrics.json and the aggregated
table), one with bad input (``controller.kp=-1``: recorded as failed by the harness, the others
kept) and one that Slurm cancels before it starts (``scancel`` in the job's setup line: recorded
as failed with Slurm's state, the others kept, the table still written); a second submit into
the same dir skips the finished jobs. No ``sacct`` warning may appear (the cluster has no
accounting; the launcher polls with ``squeue``). Two array tasks of ``benchmarks.tune.study``
(submitted with submitit as README's "Several hosts (Slurm)" shows) share one tiny study: exactly
``tune.n_trials`` COMPLETE trials in the journal and in trials.csv, none lost or repeated, both
workers contributed, best.yaml written.

The watcher's parsing, the failure message and the script's one-line errors are tested without
a cluster.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "benchmarks" / "slurm" / "local_cluster.sh"


def _cluster_reason() -> str | None:
    """Why the cluster tests cannot run here, or None."""
    if shutil.which("sbatch") is None:
        return ("sbatch is not on PATH (no Slurm here; as root on Debian/Ubuntu: "
                "benchmarks/slurm/local_cluster.sh up)")
    try:
        r = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True,
                           timeout=20)
    except (OSError, subprocess.SubprocessError) as exc:
        return f"sinfo failed ({exc}): the cluster is not up (benchmarks/slurm/local_cluster.sh up)"
    states = {s.strip().rstrip("*~#") for s in r.stdout.split()}
    if r.returncode != 0 or not states & {"idle", "mixed", "allocated"}:
        return (f"the Slurm cluster is not up (sinfo: {(r.stdout + r.stderr).strip()[:120]!r}; "
                "benchmarks/slurm/local_cluster.sh up)")
    return None


_NO_CLUSTER = _cluster_reason()
needs_cluster = pytest.mark.skipif(_NO_CLUSTER is not None, reason=str(_NO_CLUSTER))

# task 3 of the array cancels itself before the job's Python starts (a job Slurm killed)
_CANCEL_TASK_3 = ('hydra.launcher.setup=[\'if [ "$SLURM_ARRAY_TASK_ID" = 3 ]; then '
                  'scancel "$SLURM_ARRAY_JOB_ID"_3; sleep 60; fi\']')


def _submit(sweep_dir: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "benchmarks.run", "-m", "controller=standard",
           "controller.kp=1.2,3,-1,2", "scenario=short", "scenario.duration=1.0",
           "scenario.transient=0.5", "hydra/launcher=submitit_slurm",
           "hydra.launcher.partition=cpu", "hydra.launcher.timeout_min=10",
           "hydra.launcher.cpus_per_task=1", _CANCEL_TASK_3, "quiet=true",
           f"hydra.sweep.dir={sweep_dir}", "+hydra.callbacks.aggregate.figures=false"]
    env = {k: v for k, v in os.environ.items() if k != "VMSCTL_NO_RESUME"}
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def slurm_sweep(tmp_path_factory):
    """The four-job sweep, submitted twice into one dir: (dir, first, second, mtimes after the
    first submit)."""
    d = tmp_path_factory.mktemp("slurm_sweep")
    first = _submit(d)
    # jobs 2 (bad input) and 3 (cancelled) failed: the sweep names them and exits 1
    # (benchmarks/sweep/exit_status.py); the others' results and the table are kept
    assert first.returncode == 1, first.stdout[-3000:] + first.stderr[-3000:]
    assert "vmsctl: 2 of 4 jobs failed: job 2 (controller.kp=-1)" in first.stderr
    mtimes = {p.parent.name: p.stat().st_mtime_ns for p in d.glob("*/metrics.json")}
    second = _submit(d)
    assert second.returncode == 1, second.stdout[-3000:] + second.stderr[-3000:]
    return d, first, second, mtimes


def _local_metrics(kp: float) -> dict:
    """The metrics of the sweep's job with ``controller.kp=kp``, run in this process."""
    from benchmarks import run as brun
    from benchmarks.tune.study import compose_experiment

    c = compose_experiment(["controller=standard", f"controller.kp={kp}", "scenario=short",
                            "scenario.duration=1.0", "scenario.transient=0.5", "quiet=true"])
    return brun.build_experiment(c).run().metrics


def _metrics(d: Path, job: int) -> dict:
    return json.loads((d / str(job) / "metrics.json").read_text())


@needs_cluster
def test_jobs_ran_under_slurm_and_wrote_their_metrics(slurm_sweep):
    d, first, _, _ = slurm_sweep
    for job, kp in ((0, 1.2), (1, 3.0)):
        m = _metrics(d, job)
        assert m["status"] == "ok", m.get("message")
        assert m["provenance"]["config"]["controller"]["kp"] == kp
        # the same job run here, in this process: Slurm changes nothing of the result
        assert m["pos_mean_cm"] == pytest.approx(_local_metrics(kp)["pos_mean_cm"], rel=1e-9)
        assert m["energy_thrusters"] == pytest.approx(_local_metrics(kp)["energy_thrusters"],
                                                      rel=1e-9)
    # one array job, its tasks' logs in .submitit (a job really went through sbatch/srun)
    logs = sorted((d / ".submitit").glob("*_0/*_0_0_log.out"))
    assert logs and "Starting with JobEnvironment" in logs[0].read_text()
    assert "sacct" not in first.stdout + first.stderr


@needs_cluster
def test_table_lists_every_job_with_its_status(slurm_sweep):
    d, _, _, _ = slurm_sweep
    df = pd.read_csv(d / "table2.csv", dtype={"job": str})
    ours = df[df.source == "vmsctl"].set_index("job").sort_index()
    assert list(ours.index) == ["0", "1", "2", "3"]
    assert list(ours.status) == ["ok", "ok", "failed", "failed"]
    assert ours.loc["0", "pos_mean_cm"] == pytest.approx(_metrics(d, 0)["pos_mean_cm"],
                                                         rel=1e-12)
    assert "controller.kp=-1 is invalid" in ours.loc["2", "message"]


@needs_cluster
def test_job_killed_by_slurm_is_failed_with_slurms_state(slurm_sweep):
    d, first, _, _ = slurm_sweep
    m = _metrics(d, 3)
    assert m["status"] == "failed"
    assert m["message"].startswith("Slurm job ") and " CANCELLED" in m["message"]
    assert m["provenance"]["config"]["controller"]["kp"] == 2.0  # the killed job's own config
    assert (d / "3" / ".hydra" / "overrides.yaml").is_file()  # it never started
    assert "vmsctl: job 3: Slurm job" in first.stderr


@needs_cluster
def test_second_submit_skips_finished_jobs(slurm_sweep):
    d, _, second, mtimes = slurm_sweep
    out = second.stdout + "".join(p.read_text() for p in (d / ".submitit").glob("*/*_log.out"))
    assert out.count("skip (result exists") >= 2
    for job in ("0", "1"):  # finished: not run again
        assert (d / job / "metrics.json").stat().st_mtime_ns == mtimes[job]
    assert (d / "2" / "metrics.json").stat().st_mtime_ns > mtimes["2"]  # failed: re-run
    assert _metrics(d, 3)["status"] == "failed"


# two Slurm array tasks sharing one study (README "Several hosts (Slurm)", the submitit form)
_TUNE_TINY = ["controller=csma", "scenario=short", "scenario.duration=1.5",
              "scenario.transient=0.5", "tune.n_trials=4", "tune.startup_trials=2",
              "tune.n_jobs=1", "tune.reap_after=600"]


@pytest.fixture(scope="module")
def slurm_study(tmp_path_factory):
    """Two array tasks of ``benchmarks.tune.study.main`` submitted with submitit as the README
    shows:
    (study dir, the tasks' exit codes, their Slurm job ids, the tasks' stdout, submitit's log
    messages while waiting)."""
    submitit = pytest.importorskip("submitit")
    import cloudpickle
    import slurm_barrier

    from hydra_plugins.vmsctl_launcher.slurm_launcher import squeue_watcher

    cloudpickle.register_pickle_by_value(slurm_barrier)  # the job needs no path to tests/
    out = tmp_path_factory.mktemp("slurm_study") / "study"
    ex = submitit.AutoExecutor(folder=out / "slurm")
    ex.update_parameters(slurm_partition="cpu", timeout_min=10, cpus_per_task=1,
                         slurm_array_parallelism=2)
    args = [*_TUNE_TINY, f"tune.dir={out}"]
    # benchmarks.tune.study.main, each task's first trial held until both tasks are in one: both
    # contribute whatever the load (tests/slurm_barrier.py)
    jobs = ex.map_array(slurm_barrier.tune_main,
                        [args + [f"tune.worker_offset={i}"] for i in range(2)],
                        [str(out / "barrier")] * 2, [0, 1], [2, 2])
    watcher = squeue_watcher()  # README: no accounting here, poll squeue (no sacct warnings)
    for j in jobs:
        j.watcher = watcher
        watcher.register_job(j.job_id)
    seen = _Records()
    logging.getLogger("submitit").addHandler(seen)
    try:
        rcs = [j.result() for j in jobs]
    finally:
        logging.getLogger("submitit").removeHandler(seen)
    return out, rcs, [j.job_id for j in jobs], [j.stdout() or "" for j in jobs], seen.lines


class _Records(logging.Handler):
    """The messages of a logger, kept."""

    def __init__(self) -> None:
        super().__init__()
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.append(record.getMessage())


@needs_cluster
def test_two_slurm_workers_share_one_study(slurm_study):
    import optuna
    import yaml

    out, rcs, job_ids, stdouts, logged = slurm_study
    assert rcs == [0, 0], stdouts
    assert not [m for m in logged if "sacct" in m], logged[:3]
    assert len(set(job_ids)) == 2 and all("_" in j for j in job_ids)  # one array, two tasks
    # the storage: exactly n_trials COMPLETE, nothing left RUNNING/WAITING, nothing failed
    storage = optuna.storages.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(out / "study.journal")))
    (summary,) = optuna.get_all_study_summaries(storage)
    states = [tr.state.name for tr in optuna.load_study(
        study_name=summary.study_name, storage=storage).get_trials(deepcopy=False)]
    assert states == ["COMPLETE"] * 4
    # trials.csv: the same four, numbered 0..3 once each, distinct gains, from both workers
    df = pd.read_csv(out / "trials.csv")
    assert sorted(df["number"]) == [0, 1, 2, 3] and list(df["state"]) == ["COMPLETE"] * 4
    assert not df.duplicated(["kp", "kd", "ks"]).any()
    assert set(df["worker"]) == {0, 1}, df[["number", "worker", "worker_pid"]]
    assert df.groupby("worker")["worker_pid"].nunique().eq(1).all()
    assert df["worker_pid"].nunique() == 2
    for i, text in enumerate(stdouts):  # each task's own progress lines name it
        assert f"(worker {i})" in text, text[-2000:]
    best = yaml.safe_load((out / "best.yaml").read_text())
    assert best["study"]["trials"] == {"COMPLETE": 4}
    row = df[df["number"] == best["trial"]].iloc[0]
    assert best["gain_sets"]["tuned"] == {k: row[k] for k in ("kp", "kd", "ks")}


# ---------------------------------------------------------------------- without a cluster
def test_squeue_watcher_reads_states_reasons_and_left_jobs():
    pytest.importorskip("submitit")
    from hydra_plugins.vmsctl_launcher.slurm_launcher import squeue_watcher

    w = squeue_watcher(delay_s=60)
    for jid in ("7_0", "7_1", "7_2", "7_3", "8"):
        w.register_job(jid)
    w._asked = set(w._registered)
    info = w.read_info(b"7_0|COMPLETED|vm|None\n7_1|TIMEOUT|vm|TimeLimit\n"
                       b"7_[2-3%2]|PENDING||JobArrayTaskLimit\n")
    assert info["7_1"]["State"] == "TIMEOUT" and info["7_1"]["Reason"] == "TimeLimit"
    assert info["7_2"]["State"] == info["7_3"]["State"] == "PENDING"
    assert info["8"]["State"] == "LEFT_QUEUE"
    w._info_dict.update(info)
    assert w.is_done("7_1", mode="cache") and w.is_done("8", mode="cache")
    assert not w.is_done("7_2", mode="cache")
    cmd = w._make_command()
    assert cmd[0] == "squeue" and "--states=all" in cmd


def test_failure_message_names_slurms_state_and_reason():
    pytest.importorskip("submitit")
    from hydra_plugins.vmsctl_launcher.slurm_launcher import slurm_reason, squeue_watcher

    class FakeJob:
        job_id = "12_1"
        watcher = squeue_watcher()

    FakeJob.watcher._info_dict["12_1"] = {"State": "TIMEOUT", "Reason": "TimeLimit"}
    assert slurm_reason(FakeJob()) == "Slurm job 12_1 TIMEOUT (reason TimeLimit)"
    FakeJob.watcher._info_dict["12_1"] = {"State": "CANCELLED", "Reason": "None"}
    assert slurm_reason(FakeJob()) == "Slurm job 12_1 CANCELLED"


def test_poll_mode_is_checked():
    from hydra_plugins.vmsctl_launcher.slurm_launcher import SlurmLauncher

    with pytest.raises(ValueError, match="hydra.launcher.poll=sqeue is invalid"):
        SlurmLauncher(poll="sqeue", submitit_folder="x")


def test_submitit_slurm_selects_vmsctls_launcher():
    r = subprocess.run([sys.executable, "-m", "benchmarks.run", "hydra/launcher=submitit_slurm",
                        "--cfg", "hydra", "--package", "hydra.launcher"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "_target_: hydra_plugins.vmsctl_launcher.slurm_launcher.SlurmLauncher" in r.stdout
    assert "poll: auto" in r.stdout and "partition: null" in r.stdout


@pytest.fixture
def world_readable_script():
    """The cluster script copied into a fresh 0755 dir under /tmp (0644), so the test depends
    neither on where the checkout lies nor on who can read it (a clone under a 0700 dir,
    pytest's own 0700 tmp dirs); removed afterwards."""
    d = Path(tempfile.mkdtemp(prefix="vmsctl-script-", dir="/tmp"))
    try:
        d.chmod(0o755)
        copy = d / SCRIPT.name
        shutil.copyfile(SCRIPT, copy)
        copy.chmod(0o644)
        yield copy
    finally:
        shutil.rmtree(d)


def test_cluster_script_needs_root(world_readable_script):
    """The root check, run as ``nobody`` (as root) or as this user, from a world-readable copy
    of the script and in its dir; the usage line for an unknown verb."""
    script = world_readable_script
    if os.geteuid() == 0:
        if shutil.which("runuser") is None:
            pytest.skip("runuser not available to run the script as a non-root user")
        cmd = ["runuser", "-u", "nobody", "--", "bash", str(script), "up"]
    else:
        cmd = ["bash", str(script), "up"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=30, cwd=script.parent)
    assert r.returncode == 1, r.stderr
    assert r.stderr.startswith("local_cluster.sh: error: must run as root"), r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    r = subprocess.run(["bash", str(script), "sideways"], capture_output=True, text=True,
                       cwd=script.parent, timeout=30)
    assert r.returncode == 2 and "usage:" in r.stderr


def test_time_limit_stop_is_named_in_metrics(tmp_path):
    """submitit stops a job at Slurm's time-limit signal by raising inside it; the harness
    records that as failed with submitit's words, and the launcher says it was the limit."""
    from hydra.core.utils import JobReturn, JobStatus
    from omegaconf import OmegaConf

    from hydra_plugins.vmsctl_launcher.slurm_launcher import SlurmLauncher

    def job_dir(name, message):
        d = tmp_path / name
        d.mkdir()
        (d / "metrics.json").write_text(json.dumps({"status": "failed", "message": message}))
        return JobReturn(hydra_cfg=OmegaConf.create({"hydra": {"runtime": {"output_dir": str(d)}}}),
                         status=JobStatus.COMPLETED)

    class FakeJob:
        job_id = "40_1"

    launcher = SlurmLauncher(submitit_folder="x", timeout_min=5, signal_delay_s=120)
    timed_out = job_dir("t", "UncompletedJobError: Job not requeued because: timed-out too many "
                             "times.")
    other = job_dir("o", "ConfigError: controller.kp=-1 is invalid")
    for ret in (timed_out, other):
        launcher._name_time_limit(ret, FakeJob())
    m = json.loads((tmp_path / "t" / "metrics.json").read_text())
    assert m["status"] == "failed"
    assert m["message"].startswith("Slurm job 40_1: time limit (hydra.launcher.timeout_min=5)")
    assert "timed-out too many times" in m["message"]
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["message"].startswith(
        "ConfigError")


def test_study_barrier_travels_by_value_and_names_a_missing_task(tmp_path):
    """The two-task study's barrier (tests/slurm_barrier.py): pickled by value it loads in a
    Python without tests/ on its path, and a task that never arrives is named after the
    timeout (not a silent one-worker study)."""
    import cloudpickle
    import slurm_barrier

    cloudpickle.register_pickle_by_value(slurm_barrier)
    blob = tmp_path / "f.pkl"
    blob.write_bytes(cloudpickle.dumps(slurm_barrier.arrive_and_wait))
    code = ("import pickle, sys, pathlib\n"
            "assert not any(p.endswith('tests') for p in sys.path)\n"
            f"f = pickle.loads(pathlib.Path({str(blob)!r}).read_bytes())\n"
            f"f(pathlib.Path({str(tmp_path / 'b')!r}), 0, 2, 0.3)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60, cwd=tmp_path)
    assert r.returncode == 1
    assert "TimeoutError: only ['task0'] of 2 tune tasks reached their first trial" in r.stderr
    (tmp_path / "b" / "task1").touch()  # the other task arrived: no wait
    t0 = time.monotonic()
    slurm_barrier.arrive_and_wait(tmp_path / "b", 0, 2, 5.0)
    assert time.monotonic() - t0 < 1.0
