"""What a tuning study is and how it is scored: the ``tune.*`` keys (:class:`TuneConf`), the
gains a search may name (:data:`GAINS`, :data:`LAW_GAINS`), the objective and the fairness rule
(:func:`score`, :data:`FAIRNESS`, :func:`feasibility_text`) and the study's storage
(:func:`open_study`). The lower layer of :mod:`benchmarks.tune`: the study
(:mod:`.study`) and its report (:mod:`.report`) both read it; it imports neither.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vmsctl import provenance
from vmsctl.errors import ConfigError

#: the gains of a gain set (vmsctl.config.ControllerConf): the paper's K'_p, K'_d, K'_s, the
#: super-twisting k1, k2, k3 (gsta/sta) and TPIK's velocity-loop k_i and DLS damping
GAINS = ("kp", "kd", "ks", "k1", "k2", "k3", "ki", "dls_damping")


#: gains each law uses, the ones a search space may name ((12), (13), OSC have no sliding term;
#: STA has k3 = 0; TPIK's kp is its kinematic gain, kd its velocity-loop k_v); a law not listed
#: (a user's) may use kp, kd, ks. Each also as ``<gain>_scale``: a factor on the composed
#: config's value (scalar or one entry per task), e.g. ``kd_scale`` on the per-task K'_d
#: vectors of the UVMS and space plants (the lambda_rate sets), which keeps their shape.
LAW_GAINS = {"standard": ("kp", "kd"), "hydrodynamic": ("kp", "kd"),
             "smc": ("kp", "kd", "ks"), "csma": ("kp", "kd", "ks"),
             "sta": ("kp", "kd", "k1", "k2"), "gsta": ("kp", "kd", "k1", "k2", "k3"),
             "osc": ("kp", "kd"), "osc_successive": ("kp", "kd"),
             "tpik": ("kp", "kd", "ki", "dls_damping")}


_DEFAULT_LAW_GAINS = ("kp", "kd", "ks")


SCALE = "_scale"  # suffix of a searched factor on a gain (see LAW_GAINS)


#: the fairness rule the baselines were specified with (the same energy budget as the
#: reference law, no more saturation than it, up to a floor of 0.5 % of the actuator-samples:
#: one of ten thrusters at its limit for 1 s of a 20 s run), as TuneConf's budget defaults
FAIRNESS = {"energy_budget": 1.0, "saturation_budget": 1.0, "saturation_floor": 0.0,
            "saturation_margin": 0.005}


@dataclass
class TuneConf:
    """The ``tune.*`` keys (schema; defaults here, the space per law in conf/tune/<law>.yaml)."""

    n_trials: int = 40  # COMPLETE trials the study reaches (a resumed study continues to it)
    n_jobs: int = 1  # worker processes sharing the storage
    seed: int = 0  # TPE seed (see the module docstring: what it makes reproducible)
    dir: str | None = None  # default studies/<plant>-<law>-<scenario>
    storage: str | None = None  # an Optuna storage URL; default the journal file in dir
    study_name: str | None = None  # default <plant>-<law>-<scenario>
    space: dict = field(default_factory=dict)  # gain -> [low, high], log-uniform
    # plant name -> its space (replaces `space` on that plant; conf/tune/<law>.yaml)
    plant_space: dict = field(default_factory=dict)
    reference: str = "standard"  # the reference law (same plant and conditions)
    reference_gain_set: str | None = None  # default: the plant's (plant.gain_set)
    # feasibility (module docstring; defaults: the fairness rule, FAIRNESS): energy proxy <=
    # energy_budget x reference's, saturated fraction <= saturation_budget x max(ref,
    # saturation_floor) + saturation_margin (thrusters, joints each)
    energy_budget: float = 1.0
    saturation_budget: float = 1.0
    saturation_floor: float = 0.0
    saturation_margin: float = 0.005
    pos_weight: float = 0.5  # w of the error (module docstring)
    penalty: float = 10.0
    startup_trials: int = 10  # random trials before TPE's model
    batch_size: int = 2  # trials asked together, told back in trial order (reproducible)
    plots: bool = True
    reap_after: float | None = None  # s: a RUNNING trial older than this is lost (any host)
    worker_offset: int = 0  # added to the worker indices (one per Slurm array task)
    enqueue_paper: bool = True  # a new study's first trial: the composed config's gains


def score(metrics: dict, ref: dict, t: TuneConf | dict) -> dict:
    """The objective of one run's ``metrics`` against the reference's ``ref`` (module
    docstring): ``objective, error, feasible, violation`` and the ratios it used."""
    t = t if isinstance(t, dict) else dataclasses.asdict(t)
    penalty = float(t["penalty"])
    out: dict[str, Any] = {}
    w = float(t["pos_weight"])

    def num(d, k):
        v = d.get(k)
        return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else math.nan

    err = (w * num(metrics, "pos_mean_cm") / num(ref, "pos_mean_cm")
           + (1.0 - w) * num(metrics, "ori_mean") / num(ref, "ori_mean"))
    violation = 0.0
    for g in ("thrusters", "joints"):
        r = num(metrics, f"energy_{g}") / num(ref, f"energy_{g}")
        limit = float(t["saturation_budget"]) * max(num(ref, f"saturated_fraction_{g}"),
                                                    float(t["saturation_floor"])) + float(
            t.get("saturation_margin", 0.0))
        s = num(metrics, f"saturated_fraction_{g}")
        out[f"energy_ratio_{g}"] = r
        out[f"saturation_limit_{g}"] = limit
        over = (max(0.0, s / limit - 1.0) if limit > 0 else (0.0 if s <= 0 else 1.0 + s))
        violation += max(0.0, r / float(t["energy_budget"]) - 1.0) + over
    ok_run = metrics.get("status") == "ok" and math.isfinite(err) and math.isfinite(violation)
    feasible = ok_run and violation == 0.0
    if not ok_run:
        objective = 10.0 * penalty
    elif feasible:
        objective = err
    else:
        objective = err + penalty * (1.0 + violation)
    out.update(objective=objective, error=err, feasible=bool(feasible), violation=violation)
    return out


def budget_overrides(t: TuneConf) -> dict:
    """The budget keys of ``t`` that differ from the fairness rule (:data:`FAIRNESS`), with
    their values ({} under the rule as written)."""
    return {k: getattr(t, k) for k, v in FAIRNESS.items() if getattr(t, k) != v}


def feasibility_text(t: TuneConf) -> str:
    """The feasibility rule of ``t`` in words (the start line, best.yaml)."""
    if not budget_overrides(t):
        return (f"the fairness rule: energy_<g> <= ref and saturated_fraction_<g> <= ref + "
                f"{t.saturation_margin:g} for g = thrusters, joints")
    over = ", ".join(f"tune.{k}={v:g} (rule: {FAIRNESS[k]:g})"
                     for k, v in budget_overrides(t).items())
    return (f"an OVERRIDE of the fairness rule ({over}): energy_<g> <= {t.energy_budget:g} x "
            f"ref and saturated_fraction_<g> <= {t.saturation_budget:g} x max(ref, "
            f"{t.saturation_floor:g}) + {t.saturation_margin:g} for g = thrusters, joints")


def law_gains(law: str) -> tuple[str, ...]:
    """The gains of ``law`` a search space may name (:data:`LAW_GAINS`)."""
    return LAW_GAINS.get(law, _DEFAULT_LAW_GAINS)


def set_gains(ctrl: dict) -> tuple[str, ...]:
    """The keys of a gain set of the composed controller ``ctrl``: those of its selected gain
    set (in :data:`GAINS` order), else kp, kd, ks and the law's."""
    chosen = (ctrl.get("gain_sets") or {}).get(ctrl.get("gain_set"))
    keys = set(chosen) if isinstance(chosen, dict) else {*_DEFAULT_LAW_GAINS,
                                                         *law_gains(ctrl["name"])}
    return tuple(g for g in GAINS if g in keys)


def code_difference(old: dict | None, new: dict) -> str:
    """What differs between two :func:`benchmarks.run.code_identity` records, in words ("" if
    nothing; a record without them is "no code identity recorded (older code)")."""
    if not isinstance(old, dict):
        return "no code identity recorded (written by older code)"
    out = []
    for key, what in (("code_sha256", "code"), ("mjcf_sha256", "plant MJCF")):
        if old.get(key) != new.get(key):
            out.append(f"{what} hash {str(old.get(key))[:12]} != {str(new.get(key))[:12]}")
    if old.get("versions") != new.get("versions"):
        out.append("library versions "
                   + provenance.versions_difference(old.get("versions"), new["versions"]))
    return "; ".join(out)


def set_of(ctrl: dict) -> dict:
    """The composed controller's gains as a gain set."""
    return {g: ctrl[g] for g in set_gains(ctrl)}


def _storage(t: TuneConf, out_dir: Path):
    import optuna
    from optuna.storages.journal import JournalFileBackend

    if t.storage:
        s = str(t.storage)
        if s.endswith((".journal", ".log")) and "://" not in s:
            return optuna.storages.JournalStorage(JournalFileBackend(s))
        return s
    return optuna.storages.JournalStorage(JournalFileBackend(str(out_dir / "study.journal")))


def open_study(t: TuneConf, out_dir: Path, identity: str, code: dict | None = None):
    """The study of ``t`` (created where new); refused (ConfigError) where the storage holds
    a study of another configuration (``identity``), of other code (``code``,
    :func:`benchmarks.run.code_identity`: a resume must not mix trials of old and new code)
    or made with another ``tune.batch_size`` (the trial sequence depends on it). ``code``
    None (the report) skips the code and batch checks."""
    import optuna

    study = optuna.create_study(study_name=t.study_name, storage=_storage(t, out_dir),
                                direction="minimize", load_if_exists=True)
    attrs = study.user_attrs
    old = attrs.get("identity")
    where = "a dir (or tune.storage/tune.study_name) without a study of"
    if old is not None and old != identity:
        raise ConfigError("tune.dir", str(out_dir),
                          f"{where} another configuration (its identity {old[:12]} != "
                          f"{identity[:12]}: the experiment, space, budgets or objective differ)")
    if code is not None and old is not None:
        why = code_difference(attrs.get("code"), code)
        if why:
            raise ConfigError("tune.dir", str(out_dir), f"{where} other code ({why}): a resumed "
                              "study would mix trials of old and new code; use a new tune.dir")
        if attrs.get("batch_size", t.batch_size) != t.batch_size:
            raise ConfigError("tune.batch_size", t.batch_size,
                              f"{attrs['batch_size']}, the batch size the study in {out_dir} "
                              "was made with (its trial sequence depends on it)")
    if code is not None and "code" not in attrs:  # before the identity: a command that
        study.set_user_attr("code", code)  # sees the identity sees the code too
        study.set_user_attr("batch_size", t.batch_size)
    if old is None:
        study.set_user_attr("identity", identity)
    return study
