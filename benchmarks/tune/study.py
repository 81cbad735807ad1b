"""Fair gains by optimisation: ``python -m benchmarks.tune controller=LAW [overrides] tune.*=...``.

The paper tuned its gains "so that the control inputs were of similar size" (Section 6) and
gives no procedure; this is one, stated and reproducible, with `Optuna <https://optuna.org>`_.

**Config.** The experiment is composed exactly like ``benchmarks.run`` (``conf/config.yaml``,
schema :class:`vmsctl.config.ExperimentConf`, every override of ``benchmarks.run`` allowed);
the ``tune.*`` keys have their own schema, :class:`TuneConf`, with the per-law search space in
``conf/tune/<law>.yaml`` (its ``plant_space.<plant>`` replaces ``space`` on that plant;
``tune.space.kp=[0.1,100]`` overrides one range, ``~tune.space.ks`` drops a gain from the
search; gains not searched keep the composed config's values). A space names the law's gains
(:data:`LAW_GAINS`: the paper laws' K'_p, K'_d, K'_s and the baselines' k1-k3, k_i, DLS
damping), each also as ``<gain>_scale``, a factor on the composed config's value that keeps a
per-task vector's shape (the UVMS and space plants' lambda_rate sets).

**Objective** (minimised; :func:`score`). On the same plant and conditions a *reference* law
(``tune.reference``, default the standard law (12) with the plant's gains (``plant.gain_set``:
``paper`` on the AIAUV), the paper's fairness reference) is run once and its metrics cached in
``tune.dir/reference.json``. With
``w = tune.pos_weight`` (default 0.5) the steady-state end-effector error is

    error = w * pos_mean_cm / pos_mean_cm_ref + (1 - w) * ori_mean / ori_mean_ref

(Table 2's means after the transient, each normalised by the reference's: the reference scores
1). A trial is *feasible* when, for thrusters and joints each, its input-energy proxy is at most
``tune.energy_budget`` times the reference's and its saturated fraction at most
``tune.saturation_budget * max(ref, tune.saturation_floor) + tune.saturation_margin``. The
defaults are the fairness rule the baselines were specified with (:data:`FAIRNESS`): the same
energy budget as the reference (1.0 x) and no more saturation than it, up to a floor of 0.005
(0.5 % of the actuator-samples: one of ten thrusters at its limit for 1 s of a 20 s run, so a
reference that never saturates does not make a single saturated sample infeasible). Any other
value is an override: the study's first lines and ``best.yaml`` (``budgets.rule: override``,
``budgets.overrides``) name it; the rule before issue 26 was ``tune.energy_budget=1.2
tune.saturation_budget=1.5 tune.saturation_floor=0.01 tune.saturation_margin=0``. An
infeasible trial scores
``error + tune.penalty * (1 + violation)`` (violation: the summed relative excess over the
limits), so every feasible trial beats every infeasible one while ``error < tune.penalty``; a
diverged or failed run scores ``10 * tune.penalty`` and is kept as a result.

**Study.** The first trial of a new study runs the composed config's gains (the paper's;
``tune.enqueue_paper=false`` to skip), then TPE (multivariate, ``tune.startup_trials`` random
trials first), log-uniform gains
rounded to 4 significant digits (so ``best.yaml`` reproduces the trial exactly). The study lives
in ``tune.dir`` (an Optuna journal file ``study.journal``) or in ``tune.storage`` (any Optuna
storage URL, e.g. ``sqlite:///study.db`` or ``postgresql://...``). The command asks
``tune.batch_size`` trials at a time (:func:`_ask_batch`, under a file lock in ``tune.dir``),
runs them on ``tune.n_jobs`` spawned worker processes (each trial in-process there through
:meth:`vmsctl.sim.experiment.Experiment.run`; in this process for one job) and tells the results
back
in trial order once the whole batch has run (:func:`study_loop`), until ``tune.n_trials``
trials are COMPLETE. The same command again resumes: a trial left RUNNING by a killed command
on this host (its pid is gone) is marked FAIL and its parameters re-queued. A study whose
configuration (experiment, space, budgets, objective), code (:func:`benchmarks.run.code_identity`:
code and MJCF hashes, library versions) or batch size differs from the one in the storage is
refused; so is a study recorded without its code (older tuner). ``reference.json`` and
``paper.json`` are re-used only for the same config and code (:func:`_cached_run`).

**Reproducibility.** Each proposal is drawn by a TPE sampler seeded with ``(tune.seed, number
of complete trials, tune.worker_offset, place in the batch)`` (give each command sharing one
storage, e.g. each Slurm array task, its own offset) and every run is deterministic, so the
same command gives the same trials for any ``tune.n_jobs`` (trials.csv equal but for
:data:`benchmarks.tune.report.PROCESS_COLUMNS`), also after a kill and resume (the re-queued
trials have the same gains, and the proposals after them see the same history). The sequence
depends on ``tune.batch_size`` (default 2; the studies before issue 26 asked one trial per
worker as it came free, so those made with ``n_jobs=2`` cannot be reproduced). Several
commands sharing one storage are not reproducible as a sequence: which one asks next depends
on timing.

**Output** in ``tune.dir``: ``trials.csv``, ``best.yaml`` (:mod:`benchmarks.tune.report`),
``objective.png`` (objective vs trial) and ``pareto.png`` (error vs energy with the reference
and the paper's gains marked), and one progress line per finished trial on stdout.
``python -m benchmarks.tune_shipped`` re-makes every shipped set (:mod:`benchmarks.tune.shipped`).

Bad input (an unknown gain in ``tune.space``, an empty or reversed range, a budget <= 0,
``tune.n_trials`` < 1, ...) is one ``vmsctl: error: ...`` line and exit 2, before any run.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import fcntl
import hashlib
import json
import math
import multiprocessing
import os
import socket
import sys
import time
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf
from omegaconf.errors import ConfigKeyError, OmegaConfBaseException

import benchmarks  # registers the config schemas
from benchmarks import run as brun
from benchmarks.tune.objective import (  # noqa: F401 - the study's names, read from here too
    FAIRNESS,
    GAINS,
    LAW_GAINS,
    SCALE,
    TuneConf,
    budget_overrides,
    code_difference,
    feasibility_text,
    law_gains,
    open_study,
    score,
    set_gains,
    set_of,
)
from vmsctl import provenance
from vmsctl.errors import ConfigError, VmsctlError
from vmsctl.jobs import compose as jobs_compose

__all__ = ["TuneConf", "main", "score", "compose_experiment", "load_tune_conf", "GAINS",
           "LAW_GAINS", "TUNE_CONF_DIR", "law_gains", "set_gains", "resolve_gains"]

TUNE_CONF_DIR = benchmarks.CONF_DIR / "tune"
#: metrics a trial keeps (metrics.json names); the objective uses the first two
_RUN_METRICS = ("pos_mean_cm", "ori_mean", "pos_max_cm", "pos_std_mm", "ori_max", "ori_std",
                "energy_thrusters", "energy_joints", "saturated_fraction_thrusters",
                "saturated_fraction_joints", "peak_thrusters", "peak_joints",
                "chattering_thrusters", "chattering_joints", "active_set_switches", "wall_time")
_HOST = socket.gethostname()


# ---------------------------------------------------------------------------- objective


# ---------------------------------------------------------------------------- config
def _split_overrides(argv: list[str]) -> tuple[list[str], list[str]]:
    """(experiment overrides, tune overrides)."""
    exp, tune = [], []
    for tok in argv:
        key = tok.split("=", 1)[0].lstrip("+~")
        (tune if key == "tune" or key.startswith("tune.") else exp).append(tok)
    return exp, tune


def compose_experiment(overrides: list[str]) -> dict:
    """The resolved experiment config of ``overrides`` (as ``benchmarks.run`` composes it),
    checked like a run's: raises ConfigError (or Hydra's composition errors)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from vmsctl.jobs import user_laws

    user_laws.prepare(overrides)  # +controller.module=..., entry points: controller=<law>
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(benchmarks.CONF_DIR), version_base="1.3",
                               job_name="tune"):
        cfg = compose(config_name="config", overrides=list(overrides))
    container = jobs_compose.resolve_config(cfg)
    container.pop("resume", None)
    jobs_compose.validate_container(container)
    return container


def _apply_override(node, tok: str) -> None:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    o = OverridesParser.create().parse_override(tok)
    key = o.key_or_group.removeprefix("tune").lstrip(".")
    if o.is_delete():
        parent, _, name = key.rpartition(".")
        holder = OmegaConf.select(node, parent) if parent else node
        if holder is None or name not in holder:
            raise ConfigError(f"tune.{key}", None, "a key that exists (to delete with ~)")
        holder.pop(name)
        return
    value = o.value()
    if o.is_sweep_override():
        raise ConfigError(f"tune.{key}", tok.split("=", 1)[1], "one value (no sweep)")
    OmegaConf.update(node, key, value, merge=False, force_add=True)


def _check_number(key: str, value, positive: bool = True, whole: bool = False, minimum=None):
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if whole:
        ok = ok and isinstance(value, int)
    if ok and minimum is not None:
        ok = value >= minimum
    elif ok and positive:
        ok = value > 0
    if not ok:
        what = "a whole number" if whole else "a finite number"
        what += f" >= {minimum}" if minimum is not None else (" > 0" if positive else "")
        raise ConfigError(f"tune.{key}", value, what)


def load_tune_conf(law: str, overrides: list[str], plant: str | None = None) -> TuneConf:
    """TuneConf of ``law``: defaults, ``conf/tune/<law>.yaml`` (its ``plant_space.<plant>``,
    where there is one, replaces ``space``), then ``overrides`` (so ``tune.space.*`` edits the
    plant's space); checked."""
    node = OmegaConf.create(dataclasses.asdict(TuneConf()))
    f = TUNE_CONF_DIR / f"{law}.yaml"
    if f.is_file():
        node = OmegaConf.merge(node, OmegaConf.load(f))
    if plant is not None and plant in node.plant_space:
        node.space = node.plant_space[plant]
    for tok in overrides:
        try:
            _apply_override(node, tok)
        except ConfigError:
            raise
        except Exception as exc:  # Hydra's parser / OmegaConf
            raise ConfigError(tok.split("=", 1)[0], tok.partition("=")[2],
                              "key=value in Hydra's override grammar "
                              f"({jobs_compose.one_line(exc)})"
                              ) from None
    try:
        obj = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(TuneConf), node))
    except OmegaConfBaseException as exc:
        key = str(getattr(exc, "full_key", "") or "tune")
        value = OmegaConf.select(node, key, default=None)
        if isinstance(exc, ConfigKeyError):  # a key TuneConf lacks: the run CLI's message
            msg = brun.unknown_key_message(f"tune.{key}", value, TuneConf, "tune")
            raise ConfigError(f"tune.{key}", value, "a key of benchmarks.tune.TuneConf",
                              message=msg.split(": ", 1)[1]) from None
        fields = [f.name for f in dataclasses.fields(TuneConf)]
        raise ConfigError(f"tune.{key}", value,
                          f"a key of benchmarks.tune.TuneConf (one of {', '.join(fields)}) "
                          f"with a value of its type ({jobs_compose.one_line(exc.msg)})") from None
    _check_tune(obj, law)
    return obj


def _check_tune(t: TuneConf, law: str) -> None:
    _check_number("n_trials", t.n_trials, whole=True, minimum=1)
    _check_number("n_jobs", t.n_jobs, whole=True, minimum=1)
    _check_number("seed", t.seed, whole=True, minimum=0)
    _check_number("startup_trials", t.startup_trials, whole=True, minimum=0)
    _check_number("worker_offset", t.worker_offset, whole=True, minimum=0)
    _check_number("batch_size", t.batch_size, whole=True, minimum=1)
    for key in ("energy_budget", "saturation_budget", "penalty"):
        _check_number(key, getattr(t, key))
    for key in ("saturation_floor", "saturation_margin"):
        _check_number(key, getattr(t, key), minimum=0.0)
    if t.reap_after is not None:
        _check_number("reap_after", t.reap_after)
    if not (isinstance(t.pos_weight, (int, float)) and 0.0 <= t.pos_weight <= 1.0):
        raise ConfigError("tune.pos_weight", t.pos_weight, "a number in [0, 1]")
    from vmsctl.control.laws import LAWS

    if t.reference not in LAWS:
        raise ConfigError("tune.reference", t.reference, f"one of {sorted(LAWS)}")
    names = law_gains(law)
    usable = (*names, *(g + SCALE for g in names))
    if not t.space:
        raise ConfigError("tune.space", {}, f"at least one gain of {law} with a range, e.g. "
                          f"tune.space.kp=[0.1,100] (gains of {law}: {', '.join(names)}, "
                          f"each also as <gain>{SCALE})")
    for gain, rng in t.space.items():
        if gain not in usable:
            raise ConfigError(f"tune.space.{gain}", rng, f"a gain of {law}: one of "
                              f"{', '.join(names)}, or one of them with {SCALE} (a factor on "
                              f"the configured value) (remove it with ~tune.space.{gain})")
        if gain.endswith(SCALE) and gain.removesuffix(SCALE) in t.space:
            raise ConfigError(f"tune.space.{gain}", rng, f"either {gain.removesuffix(SCALE)} "
                              f"or {gain} in one space, not both")
        ok = (isinstance(rng, (list, tuple)) and len(rng) == 2
              and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                      and math.isfinite(v) for v in rng))
        if not ok or not 0 < rng[0] < rng[1]:
            raise ConfigError(f"tune.space.{gain}", list(rng) if ok else rng,
                              "[low, high] with 0 < low < high (a log-uniform range)")


# ---------------------------------------------------------------------------- gains


def _scaled(value, factor: float):
    """``value`` (a number or nested lists of them) times ``factor``, 4 significant digits."""
    if isinstance(value, (list, tuple)):
        return [_scaled(v, factor) for v in value]
    return float(f"{float(value) * factor:.4g}")


def resolve_gains(ctrl: dict, params: dict) -> dict:
    """The gains a trial runs: a searched ``<g>`` as it is, a searched ``<g>_scale`` times the
    composed ``ctrl[g]`` (per entry, keeping a per-task vector's shape)."""
    out = {}
    for name, v in params.items():
        if name.endswith(SCALE):
            g = name.removesuffix(SCALE)
            out[g] = _scaled(ctrl[g], v)
        else:
            out[name] = v
    return out


# ---------------------------------------------------------------------------- runs
def _law_overrides(exp_overrides: list[str]) -> list[str]:
    """``exp_overrides`` without those of the controller (the reference's own config)."""
    return [o for o in exp_overrides
            if not o.split("=", 1)[0].lstrip("+~").startswith("controller")]


def with_gains(container: dict, gains: dict, name: str = "tuned") -> dict:
    """A copy of ``container`` running ``gains`` as gain set ``name`` (quiet)."""
    c = copy.deepcopy(container)
    c["quiet"] = True
    ctrl = c["controller"]
    full = {g: ctrl[g] for g in set_gains(ctrl)} | dict(gains)
    ctrl.update(full)
    ctrl["gain_sets"] = dict(ctrl.get("gain_sets") or {}) | {name: full}
    ctrl["gain_set"] = name
    return c


def run_metrics(container: dict) -> dict:
    """Run ``container`` in this process: its metrics (:data:`_RUN_METRICS`, status, message);
    a failure to build or run is status ``failed`` (a result, never an exception)."""
    t0 = time.perf_counter()
    try:
        res = brun.build_experiment(container).run()
        m, status, message = res.metrics, res.status, res.message
    except Exception as exc:  # noqa: BLE001 - a trial that raises is a result
        cause = exc.__cause__ if isinstance(exc, jobs_compose.BuildError) else exc
        m, status, message = {}, "failed", brun.error_message(cause)
    out = {k: provenance._jsonable(m.get(k)) for k in _RUN_METRICS}
    for k, v in m.items():  # every other scalar metric of the run (e.g. pos_rate), lists joined
        if k not in out and k not in ("controller", "message"):
            if isinstance(v, (list, tuple)):
                v = "; ".join(map(str, v))
            if v is None or isinstance(v, (int, float, str, bool)):
                out[k] = provenance._jsonable(v)
    out["wall_time"] = out["wall_time"] if out["wall_time"] is not None else \
        time.perf_counter() - t0
    out.update(status=status, message=message or "")
    return out


def _cached_run(path: Path, container: dict, label: str) -> dict:
    """Metrics of ``container``, cached in ``path`` under its config hash and the code that
    ran it (:func:`benchmarks.run.code_identity`: code and MJCF hashes, library versions); a
    cache of another config or code is run again, the reason printed."""
    chash = provenance.config_hash(container)
    code = brun.code_identity(container)
    if path.is_file():
        try:
            old = json.loads(path.read_text())
            why = ("another config" if old.get("config_sha256") != chash else
                   code_difference(old.get("code"), code))
            if not why:
                return old["metrics"]
            print(f"[tune] {path} is of {why}: running it again", flush=True)
        except (OSError, ValueError, KeyError):
            pass
    print(f"[tune] running {label} once ({container['controller']['name']}, gains "
          f"{_gains_text(set_of(container['controller']))}) -> {path}", flush=True)
    m = run_metrics(dict(container, quiet=True))
    brun.write_json_atomic(path, {"config_sha256": chash, "code": code, "label": label,
                                  "gains": set_of(container["controller"]),
                                  "metrics": m, "config": container})
    return m


def _gains_text(gains: dict) -> str:
    def one(v):
        if isinstance(v, (int, float)):
            return f"{v:.4g}"
        flat = np.ravel(np.concatenate([np.ravel(x) for x in v])) if v else []
        return f"[{len(flat)} entries]"

    return ", ".join(f"{g}={one(v)}" for g, v in gains.items())


# ---------------------------------------------------------------------------- study


def study_identity(container: dict, t: TuneConf) -> str:
    """sha256 of what makes two studies comparable: the experiment and the objective (not
    n_trials, n_jobs, seed, dir, storage, plots)."""
    keep = {k: v for k, v in dataclasses.asdict(t).items()
            if k not in ("n_trials", "n_jobs", "seed", "dir", "storage", "study_name", "plots",
                         "plant_space", "batch_size",
                         "startup_trials", "reap_after", "worker_offset", "enqueue_paper")}
    text = provenance.canonical_json({"experiment": provenance.experiment_config(container),
                                      "tune": provenance._jsonable(keep)})
    return hashlib.sha256(text.encode()).hexdigest()


@contextlib.contextmanager
def _locked(path: Path):
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _proc_start(pid: int) -> str | None:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _alive(worker: dict) -> bool:
    pid = int(worker.get("pid", -1))
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return worker.get("start") is None or _proc_start(pid) == worker.get("start")


def _reap(study, law: str, reap_after: float | None = None) -> None:
    """Re-queue the trials left RUNNING by a dead worker of this host, or (``reap_after`` s)
    by a worker of any host that started them longer ago than that (call under the lock)."""
    import datetime as dt

    from optuna.trial import TrialState

    for tr in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        w = tr.user_attrs.get("worker")
        start = tr.datetime_start
        now = dt.datetime.now(start.tzinfo) if start is not None else None
        old = reap_after is not None and start is not None and \
            (now - start).total_seconds() > reap_after
        if not old and w is not None and (w.get("host") != _HOST or _alive(w)):
            continue
        study.tell(tr.number, state=TrialState.FAIL)
        if tr.params:
            study.enqueue_trial(tr.params, user_attrs={"retry_of": tr.number})
        print(f"[tune {law}] trial {tr.number} was left running by a killed worker "
              f"({w}); marked FAIL, its gains re-queued", flush=True)


def _ask_batch(study, t: TuneConf, law: str, lock: Path) -> list[tuple]:
    """Under the lock: reap, count, and ask the next batch of up to ``tune.batch_size`` trials
    ([] when the study is full): ``(trial, gains)`` in trial order. Each proposal comes from a
    TPE sampler seeded with (seed, complete trials, worker offset, place in the batch): the
    same history gives the same batch whatever ``tune.n_jobs`` runs it."""
    import optuna
    from optuna.trial import TrialState

    with _locked(lock):
        _reap(study, law, t.reap_after)
        trials = study.get_trials(deepcopy=False,
                                  states=(TrialState.COMPLETE, TrialState.RUNNING))
        n_complete = sum(tr.state == TrialState.COMPLETE for tr in trials)
        batch = []
        for k in range(min(t.batch_size, t.n_trials - len(trials))):
            # SeedSequence: nearby integer seeds give correlated first draws of MT19937
            seed = int(np.random.SeedSequence([t.seed, n_complete, t.worker_offset, k]
                                              ).generate_state(1)[0])
            study.sampler = optuna.samplers.TPESampler(  # constant liar: the batch's RUNNING
                seed=seed, n_startup_trials=t.startup_trials, multivariate=True,
                constant_liar=True)
            trial = study.ask()
            gains = {g: float(f"{trial.suggest_float(g, lo, hi, log=True):.4g}")
                     for g, (lo, hi) in t.space.items()}
            trial.set_user_attr("worker", {"host": _HOST, "pid": os.getpid(),
                                           "start": _proc_start(os.getpid()),
                                           "index": t.worker_offset})
            batch.append((trial, gains))
        return batch


def _enqueue_start(t: TuneConf, out: Path, identity: str, ctrl: dict, law: str) -> None:
    """Queue the composed config's gains (the paper's, by default) as a new study's first
    trial (a known, usually feasible start for TPE); not on resume."""
    start = {g: 1.0 if g.endswith(SCALE) else ctrl[g] for g in t.space}
    inside = all(isinstance(v, (int, float)) and lo <= v <= hi
                 for v, (lo, hi) in zip(start.values(), t.space.values(), strict=True))
    with _locked(out / ".tune.lock"):
        study = open_study(t, out, identity)
        if study.get_trials(deepcopy=False):
            return
        if not inside:
            print(f"[tune {law}] the {ctrl['gain_set']} gains {start} are outside tune.space: "
                  "not queued as the first trial", flush=True)
            return
        study.enqueue_trial(start, user_attrs={"enqueued": ctrl["gain_set"]})


def _progress(law, number, params, n_trials, worker, m, s, best) -> str:
    def f(v, spec):
        return "nan" if v is None or not math.isfinite(v) else format(v, spec)

    return (f"[tune {law}] trial {number} (worker {worker}) {m['status']}: "
            f"objective {f(s['objective'], '.4g')}"
            f" ({'feasible' if s['feasible'] else 'infeasible'})"
            f" error {f(s['error'], '.4g')}: pos {f(m['pos_mean_cm'], '.3f')} cm,"
            f" ori {f(m['ori_mean'], '.3e')}; energy x ref thr"
            f" {f(s['energy_ratio_thrusters'], '.2f')} joints {f(s['energy_ratio_joints'], '.2f')};"
            f" sat {f(m['saturated_fraction_thrusters'], '.3f')}/"
            f"{f(m['saturated_fraction_joints'], '.3f')}; gains {_gains_text(params)};"
            f" wall {f(m['wall_time'], '.1f')} s; best so far {f(best, '.4g')}"
            f" [{n_trials} wanted]")


def _evaluate(containers: list[dict], pool) -> list[dict]:
    """:func:`run_metrics` of each of ``containers``, in order: in this process (``pool``
    None) or on the pool's worker processes."""
    if pool is None:
        return [run_metrics(c) for c in containers]
    return list(pool.map(run_metrics, containers))


def _worker_pool(n_jobs: int):
    """``n_jobs`` spawned worker processes (a context manager; None for one job: in-process)."""
    if n_jobs == 1:
        return contextlib.nullcontext(None)
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(max_workers=n_jobs,
                               mp_context=multiprocessing.get_context("spawn"))


def study_loop(container: dict, t: TuneConf, ref: dict, law: str, out: Path, identity: str,
               code: dict, pool=None) -> int:
    """Ask a batch (:func:`_ask_batch`), run it (on ``pool``'s workers, or here), tell the
    results back in trial order, until the study holds ``tune.n_trials`` COMPLETE trials;
    returns how many trials this command ran. Telling in trial order after the whole batch
    makes the sequence of trials independent of ``tune.n_jobs`` and of the workers' timing."""
    study = open_study(t, out, identity, code)
    done = 0
    while batch := _ask_batch(study, t, law, out / ".tune.lock"):
        runs = [with_gains(container, resolve_gains(container["controller"], g))
                for _, g in batch]
        for (trial, _), ran, m in zip(batch, runs, _evaluate(runs, pool), strict=True):
            params = dict(trial.params)
            s = score(m, ref, t)
            trial.set_user_attr("metrics", m)
            trial.set_user_attr("score", provenance._jsonable(s))
            trial.set_user_attr("gains", set_of(ran["controller"]))
            try:
                study.tell(trial, s["objective"])
            except ValueError as exc:  # reaped meanwhile (tune.reap_after too short)
                print(f"[tune {law}] trial {trial.number} finished after it was reaped "
                      f"({exc}); its re-queued copy counts instead", flush=True)
                continue
            done += 1
            try:
                best = study.best_value
            except ValueError:
                best = math.nan
            print(_progress(law, trial.number, params, t.n_trials, t.worker_offset, m, s,
                            best), flush=True)
    return done


# ---------------------------------------------------------------------------- main
def _setup(argv: list[str]):
    exp_over, tune_over = _split_overrides(argv)
    container = compose_experiment(exp_over)
    law = container["controller"]["name"]
    t = load_tune_conf(law, tune_over, container["plant"]["name"])
    plant, scen = container["plant"]["name"], container["scenario"]["name"]
    t.study_name = t.study_name or f"{plant}-{law}-{scen}"
    t.dir = str(Path(t.dir or f"studies/{t.study_name}"))
    ref_container = compose_experiment(_law_overrides(exp_over) + [f"controller={t.reference}"] + (
        [f"controller.gain_set={t.reference_gain_set}"] if t.reference_gain_set else []))
    t.reference_gain_set = ref_container["controller"]["gain_set"]
    brun.build_experiment(with_gains(container, resolve_gains(
        container["controller"], {g: lo for g, (lo, _) in t.space.items()})))
    return exp_over, container, law, t, ref_container


def dirty_warning(law: str) -> str | None:
    """One warning line where the checkout has uncommitted changes to tracked files or
    untracked files (best.yaml records both), else None."""
    git = provenance.git_info()
    if not git or not (git.get("dirty") or git.get("untracked")):
        return None
    return (f"[tune {law}] WARNING: the checkout (commit {git['commit'][:12]}) is not clean "
            f"(tracked files changed: {git.get('dirty')}, untracked files: "
            f"{git.get('untracked')}); best.yaml records it: a shipped set is made at a clean "
            "commit (python -m benchmarks.tune_shipped)")


def _start_lines(law: str, t: TuneConf, out: Path, container: dict, ref: dict,
                 paper: dict) -> list[str]:
    """What a study prints before its first trial: the study, the feasibility rule, and
    warnings (idle workers, a paper set over the energy budget on a short scenario)."""
    lines = [f"[tune {law}] study {t.study_name} in {t.storage or out / 'study.journal'}: "
             f"{t.n_trials} trials in batches of {t.batch_size}, {t.n_jobs} worker(s), seed "
             f"{t.seed}; reference {t.reference} ({t.reference_gain_set}): pos "
             f"{ref['pos_mean_cm']:.3f} cm, ori {ref['ori_mean']:.3e}",
             f"[tune {law}] feasible: {feasibility_text(t)}"]
    if t.n_jobs > t.batch_size:
        lines.append(f"[tune {law}] note: tune.n_jobs={t.n_jobs} > tune.batch_size="
                     f"{t.batch_size}: {t.n_jobs - t.batch_size} worker(s) idle (the trial "
                     "sequence depends on the batch size, not on n_jobs)")
    lines.extend(filter(None, [dirty_warning(law), short_budget_note(law, t, container,
                                                                       ref, paper)]))
    return lines


def short_budget_note(law: str, t: TuneConf, container: dict, ref: dict,
                      paper: dict) -> str | None:
    """A line where the scenario's steady state is short against its transient (the energy
    proxy integrates the whole run, so the first transient dominates it) and the composed
    gains exceed the energy budget there; None otherwise."""
    sc = container["scenario"]
    if sc["duration"] - sc["transient"] >= sc["transient"]:
        return None
    s = score(paper, ref, t)
    ratio = max(s["energy_ratio_thrusters"], s["energy_ratio_joints"])
    if not (math.isfinite(ratio) and ratio > t.energy_budget):
        return None
    return (f"[tune {law}] note: on scenario {sc['name']} ({sc['duration']:g} s, transient "
            f"{sc['transient']:g} s) the energy is dominated by the first transient: the "
            f"{container['controller']['gain_set']} gains use {ratio:.2f} x the reference's "
            f"(budget {t.energy_budget:g} x): the budget may be out of reach on this scenario "
            "(docs/tuning.md); tune on the plant's 20 s scenario for a set to ship")


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # the checkout's commit, state and code hash as this process imported it (both cached
    # per process): a commit made while the study runs must not be recorded as its code
    provenance.git_info()
    provenance.code_hash()
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if any(a in ("-m", "--multirun") for a in argv):
        print("vmsctl: error: ConfigError: -m is invalid here: expected overrides of one "
              "experiment (benchmarks.tune runs its own study; set tune.n_jobs for workers)",
              file=sys.stderr)
        return 2
    try:
        exp_over, container, law, t, ref_container = _setup(argv)
        out = Path(t.dir)
        identity, code = study_identity(container, t), brun.code_identity(container)
        out.mkdir(parents=True, exist_ok=True)
        open_study(t, out, identity, code)
    except (VmsctlError, jobs_compose.BuildError) as exc:
        cause = exc.__cause__ if isinstance(exc, jobs_compose.BuildError) else exc
        print(f"vmsctl: error: {brun.error_message(cause)}", file=sys.stderr, flush=True)
        return 2
    except jobs_compose.COMPOSE_ERRORS as exc:
        print(f"vmsctl: error: {brun.describe_hydra_error(exc, argv)}", file=sys.stderr,
              flush=True)
        return 2
    if t.enqueue_paper:
        _enqueue_start(t, out, identity, container["controller"], law)
    t0 = time.perf_counter()
    ref = _cached_run(out / "reference.json", ref_container, "the reference law")
    if ref.get("status") != "ok":
        print(f"vmsctl: error: the reference law {t.reference} did not run ok on this "
              f"configuration (status {ref.get('status')}: {ref.get('message')}); pick another "
              "tune.reference", file=sys.stderr, flush=True)
        return 1
    paper_container = with_gains(container, {}, name=container["controller"]["gain_set"])
    paper = (ref if provenance.config_hash(paper_container) == provenance.config_hash(
        dict(ref_container, quiet=True)) else _cached_run(
        out / "paper.json", paper_container,
        f"{law} with its {container['controller']['gain_set']} gains"))
    print("\n".join(_start_lines(law, t, out, container, ref, paper)), flush=True)
    bad = _run_study(container, t, ref, law, out, identity, code)
    from benchmarks.tune import report as tune_report

    # under the ask lock: with several commands on one study (Slurm tasks), the last to stop
    # reads the study last and so writes last; a slower one's older snapshot cannot win
    with _locked(out / ".tune.lock"):
        summary = tune_report.write_outputs(out, t, container, exp_over, ref_container, ref,
                                            paper, identity, wall=time.perf_counter() - t0)
    print(summary, flush=True)
    from benchmarks.sweep.report import write_report_quietly

    write_report_quietly(out, "the study")
    return 1 if bad else 0


def _run_study(container, t, ref, law, out, identity, code) -> bool:
    """:func:`study_loop` on ``tune.n_jobs`` workers; True where a worker process died (its
    batch stays RUNNING: the same command re-queues it once this process is gone)."""
    from concurrent.futures.process import BrokenProcessPool

    try:
        with _worker_pool(t.n_jobs) as pool:
            study_loop(container, t, ref, law, out, identity, code, pool)
    except BrokenProcessPool as exc:
        print(f"vmsctl: error: a worker process of the study died ({exc}); its batch is "
              "re-queued when the same command runs again", file=sys.stderr, flush=True)
        return True
    return False


if __name__ == "__main__":
    sys.exit(main())
