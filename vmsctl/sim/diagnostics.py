"""What a user must know about a finished run: the sliding condition and the run's warnings.

Status (``ok | diverged | failed``) is about numerical health only. A run can end ``ok`` and
still mean little: the thrusters saturated most of the time, the disturbance beat the sliding
gain, the boundary layer is stiffer than the time step resolves. :func:`run_warnings` turns
the metrics into a list of one-line warnings (``metrics.json["warnings"]``), each against a
threshold of :class:`vmsctl.config.WarningsConf` (config keys ``warnings.*``). Each line starts
with its kind (``saturation``, ``sliding condition``, ``boundary layer``, ``active-set
switching``, ``steady-state error``) and a colon; :func:`warning_tags` lists the kinds (the
warnings column of the aggregated table).

The sliding condition of the paper's proof of Theorem 10 (Section 5, the line after (26)):
diag(K'_s_i) - |Jbar_i^+T f| >= kappa 1 for some kappa > 0, element-wise, for every task i.
:func:`sliding_margin` gives min_k (K'_s_i,kk - |(Jbar_i^+T f)_k|) per task from the
controller's decomposition and the disturbance f (MuJoCo coordinates, ``qfrc``); negative means
the condition fails for that task at that state.
"""

from __future__ import annotations

import math

import numpy as np

from vmsctl.control.hierarchy import Decomposition, block_slices

__all__ = ["sliding_margin", "task_margins", "boundary_layer_bandwidth", "run_warnings",
           "warning_tags", "saturation_onsets", "loss_cause", "SUSTAINED_S"]

#: s: an actuator held at a limit at least this long counts as a sustained saturation
SUSTAINED_S = 0.1


def sliding_margin(dec: Decomposition, Ks: np.ndarray, qfrc: np.ndarray) -> np.ndarray:
    """Per task i: min_k (K'_s_i,kk - |(Jbar_i^+T f)_k|), the paper's sliding-condition margin.

    ``dec``: the controller's decomposition at the state (Jbar^+ = [Jbar_1^+ ... Jbar_r^+],
    d x m); ``Ks``: K'_s (m x m, block diagonal, unprojected: ``controller.Ks``); ``qfrc``: the
    disturbance f as a generalised force in the decomposition's coordinates (nv). A task whose
    Jbar_i is cut to zero has Jbar_i^+ = 0 and margin min diag(K'_s_i)."""
    starts = np.cumsum([0, *dec.dims[:-1]])
    return task_margins(dec.Jbar_pinv, np.diag(Ks), starts, np.asarray(qfrc, dtype=float))


def task_margins(Jbar_pinv: np.ndarray, ks: np.ndarray, starts: np.ndarray,
                 qfrc: np.ndarray) -> np.ndarray:
    """:func:`sliding_margin` from its pieces: Jbar^+ (d x m), diag K'_s (m), the first row of
    each task (``starts``, int) and f (d); vectorised (a few microseconds)."""
    return np.minimum.reduceat(ks - np.abs(qfrc @ Jbar_pinv), starts)


def boundary_layer_bandwidth(dec: Decomposition, Kd: np.ndarray, Ks: np.ndarray,
                             eps: float) -> np.ndarray:
    """Per task i: the fastest rate (1/s) of the s-dynamics Lambda_i s_dot = -G_i s inside the
    boundary layer of (15), G_i = K'_d_i + K'_s_i / eps (docs/plants.md): the largest eigenvalue
    of Lambda_i^{-1/2} G_i Lambda_i^{-1/2} on the range of Lambda_i (directions the hierarchy
    cut have no dynamics). NaN for a task cut to zero (no Lambda_i).

    With gains equal in every direction this is g / lambda_min(Lambda_i); with per-direction
    gains (the UVMS and space sets) it is at most max(g) / lambda_min(Lambda_i), which pairs the
    largest gain with the lightest direction whether or not they are the same direction."""
    g = np.diag(Kd) + np.diag(Ks) / eps
    out = []
    for i, sl in enumerate(block_slices(dec.dims)):
        if dec.ranks[i] == 0:
            out.append(math.nan)
            continue
        lam, U = np.linalg.eigh(dec.Lambda[sl, sl])
        keep = lam > 1e-12 * max(1.0, float(lam.max()))
        if not keep.any():
            out.append(math.nan)
            continue
        W = U[:, keep] / np.sqrt(lam[keep])  # Lambda^{-1/2} on its range
        out.append(float(np.linalg.eigvalsh(W.T @ (g[sl, None] * W)).max()))
    return np.array(out)


def saturation_onsets(t: np.ndarray, u: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                      names: list[str], sustained: float = SUSTAINED_S) -> list[dict]:
    """Every actuator's first sustained saturation, earliest first: ``{"actuator", "t",
    "duration", "limit", "fraction_after"}`` for each actuator held at a limit (within 1e-9 of
    lo or hi) for at least ``sustained`` s without a break; ``t`` its start, ``duration`` that
    interval's length, ``limit`` ``"upper"`` / ``"lower"``, ``fraction_after`` the share of the
    samples from ``t`` on at a limit. From the run's per-step time series (t, u: n x nu)."""
    out = []
    ok = np.all(np.isfinite(u), axis=1)
    t, u = t[ok], u[ok]
    if len(t) < 2:
        return out
    for a, name in enumerate(names):
        up, dn = u[:, a] >= hi[a] - 1e-9, u[:, a] <= lo[a] + 1e-9
        for flags, side in ((up, "upper"), (dn, "lower")):
            if not flags.any():
                continue
            # runs of consecutive True samples: starts and (exclusive) ends
            edge = np.diff(np.concatenate([[0], flags.astype(np.int8), [0]]))
            starts, ends = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1)
            dur = t[np.minimum(ends, len(t) - 1)] - t[starts]
            long = np.flatnonzero(dur >= sustained)
            if long.size:
                j = long[0]
                k = starts[j]
                out.append({"actuator": name, "t": float(t[k]), "duration": float(dur[j]),
                            "limit": side, "fraction_after": float(np.mean((up | dn)[k:]))})
    out.sort(key=lambda r: r["t"])
    return out


def loss_cause(metrics: dict, onsets: list[dict], t: np.ndarray | None = None,
               ee_pos: np.ndarray | None = None) -> str | None:
    """Why a run that ends above its initial error lost control, from its diagnostics (None
    for a run that did not). The error's growth starts at its minimum over the run, t_min
    (from ``t``, ``ee_pos``; the end of the run without them); the cause named is every
    sustained saturation (:func:`saturation_onsets`) that begins in [t_min - 1 s,
    t_min + 0.5 s] and keeps its actuator at a limit at least half of the rest of the run;
    else those holding at least half the rest wherever they begin; else that no actuator was
    held at a limit (not a saturation)."""
    ss, p0 = metrics.get("pos_mean_cm"), metrics.get("initial_pos_cm")
    if not (isinstance(ss, float) and isinstance(p0, float) and math.isfinite(ss)
            and p0 > 0 and ss > p0):
        return None
    t_min = math.inf
    if t is not None and ee_pos is not None and len(ee_pos) and np.any(np.isfinite(ee_pos)):
        t_min = float(t[int(np.nanargmin(ee_pos))])
    head = f"ee position error grew ({ss:.3g} cm in the steady state > {p0:.3g} cm initial"
    head += f", growing from t={t_min:.3g} s)" if math.isfinite(t_min) else ")"
    held = [r for r in onsets if r["fraction_after"] >= 0.5]
    near = [r for r in held if t_min - 1.0 <= r["t"] <= t_min + 0.5]
    pick = near or held
    if not pick:
        return f"{head}; no actuator held at a limit >= {SUSTAINED_S:g} s for half the rest " \
               "of the run: not saturation"
    parts = [f"{r['actuator']} at its {r['limit']} limit from t={r['t']:.3g} s "
             f"({100 * r['fraction_after']:.0f} % of the run after)" for r in pick[:4]]
    return f"{head}; sustained saturation: " + "; ".join(parts)


def _fmt(x: float) -> str:
    return f"{x:.3g}"


def run_warnings(metrics: dict, thresholds, control_period: float) -> list[str]:
    """One line per thing a user must know about the run in ``metrics`` (see the module doc).

    ``thresholds``: a :class:`vmsctl.config.WarningsConf`; ``control_period``: the time step
    (callback mode) or the sampling period (sampled mode), s. Reads the keys
    ``saturated_fraction_*``, ``sliding_margin_<task>`` (+ ``_t``), ``bandwidth_<task>``,
    ``active_set_switch_rate``, ``pos_mean_cm`` and ``initial_pos_cm`` where present."""
    w: list[str] = []
    th = thresholds
    for key in ("thrusters", "joints"):
        frac = metrics.get(f"saturated_fraction_{key}")
        if isinstance(frac, float) and frac > th.saturation:
            w.append(f"saturation: {key} at a limit {100 * frac:.0f} % of the run "
                     f"(> warnings.saturation={th.saturation:g})")
    for k, v in metrics.items():
        if k.startswith("sliding_margin_") and not k.endswith("_t") and isinstance(v, float) \
                and v < th.sliding_margin:
            task = k[len("sliding_margin_"):]
            t = metrics.get(f"{k}_t")
            at = f" at t={t:.3f} s" if isinstance(t, float) else ""
            w.append(f"sliding condition: K'_s >= |Jbar_i^+T f| violated for task {task}, "
                     f"margin {_fmt(v)}{at} (< warnings.sliding_margin={th.sliding_margin:g})")
    for k, v in metrics.items():
        if k.startswith("bandwidth_") and isinstance(v, float) and math.isfinite(v) \
                and v * control_period > th.bandwidth_dt:
            task = k[len("bandwidth_"):]
            w.append(f"boundary layer: task {task}, (K'_d + K'_s/eps)/Lambda = {_fmt(v)} 1/s, "
                     f"{_fmt(v * control_period)} per control period {control_period:g} s "
                     f"(> warnings.bandwidth_dt={th.bandwidth_dt:g}: not resolved)")
    rate = metrics.get("active_set_switch_rate")
    if isinstance(rate, float) and rate > th.switch_rate:
        w.append(f"active-set switching: {_fmt(rate)} switches per s "
                 f"(> warnings.switch_rate={th.switch_rate:g})")
    ss, p0 = metrics.get("pos_mean_cm"), metrics.get("initial_pos_cm")
    if isinstance(ss, float) and isinstance(p0, float) and p0 > 0 and math.isfinite(ss) \
            and ss > th.error_growth * p0:
        w.append(f"steady-state error: ee position {_fmt(ss)} cm above the initial {_fmt(p0)} cm "
                 f"(> warnings.error_growth={th.error_growth:g} x initial)")
    return w


def warning_tags(warnings) -> str:
    """The kinds of ``warnings`` (the text before each line's first colon), each once, in
    order, joined by ``", "``; ``""`` for none (or for anything that is not a list)."""
    if not isinstance(warnings, list | tuple):
        return ""
    tags: list[str] = []
    for w in warnings:
        tag = str(w).split(":", 1)[0].strip()
        if tag and tag not in tags:
            tags.append(tag)
    return ", ".join(tags)
