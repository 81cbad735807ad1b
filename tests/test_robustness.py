"""Robustness as a study (issue 15): random model error, sensing, sea-state disturbances, the
continuous rank rules, and the robustness / Monte Carlo experiments with their aggregation.

The sweeps here are tiny (1 s runs, offset 0 so the error is the disturbance's and the model
error's, not the start's) to stay within the CI budget; the full studies are in the README.
"""

from __future__ import annotations

import gzip
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pytest
from cli_env import warnings_env
from figcheck import pdf_pages, png_colours

from vmsctl.config import ExperimentConf
from vmsctl.control.hierarchy import activation, decompose
from vmsctl.errors import ConfigError
from vmsctl.sim.experiment import Experiment, run_experiment
from vmsctl.sim.uncertainty import perturb_model

ROOT = Path(__file__).resolve().parent.parent


def _env() -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("HYDRA_FULL_ERROR", "VMSCTL_NO_RESUME")}
    return warnings_env(env)


def _cli(args, timeout=300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "benchmarks.run", *args], cwd=ROOT,
                          env=_env(), capture_output=True, text=True, timeout=timeout)


# ---------------------------------------------------------------------------- model error
def test_random_model_error_is_seeded_bounded_and_leaves_the_plant(aiauv):
    m = aiauv.model
    mass0, grav0 = m.body_mass.copy(), m.body_gravcomp.copy()
    a, pa, _ = perturb_model(m, 0.4, seed=3)
    b, pb, _ = perturb_model(m, 0.4, seed=3)
    c, _, _ = perturb_model(m, 0.4, seed=4)
    assert np.array_equal(m.body_mass, mass0) and np.array_equal(m.body_gravcomp, grav0)
    assert np.array_equal(a.body_mass, b.body_mass) and np.array_equal(a.body_pos, b.body_pos)
    assert not np.array_equal(a.body_mass, c.body_mass)
    links = [k for k in range(1, m.nbody) if m.body_gravcomp[k] == 0]
    cbs = [k for k in range(1, m.nbody) if m.body_gravcomp[k] > 0]
    r = a.body_mass[links] / m.body_mass[links]
    assert np.all((r >= 0.6) & (r <= 1.4)) and r.std() > 0.05  # +-40 %, really spread
    ri = a.body_inertia[links] / m.body_inertia[links]
    assert np.all((ri >= 0.6) & (ri <= 1.4))
    # weight (in g) and buoyancy: +-2 %
    w = a.body_mass[links] * (1 - a.body_gravcomp[links]) / m.body_mass[links]
    assert np.all(np.abs(w - 1) <= 0.02 + 1e-12)
    assert np.all(np.abs(a.body_gravcomp[cbs] / m.body_gravcomp[cbs] - 1) <= 0.02 + 1e-12)
    assert np.all(np.abs(a.body_ipos[links] - m.body_ipos[links]) <= 0.4 * 0.02 + 1e-12)
    assert np.all(np.abs(a.actuator_gainprm[:, 0] - 1) <= 0.4)
    assert set(pa.mass) == set(links) and set(pa.buoyancy) == set(cbs)


def _short(**kw) -> ExperimentConf:
    c = ExperimentConf()
    c.quiet = True
    c.scenario.duration = kw.pop("duration", 0.3)
    c.scenario.transient = min(0.1, c.scenario.duration / 2)
    for k, v in kw.items():
        group, key = k.split("__")
        setattr(getattr(c, group), key, v)
    return c


def test_zero_spread_reproduces_the_exact_model_bit_for_bit():
    """The controller-side model path with spread 0 (its own MjData, compiled) equals
    the plant-model run (compiled callback) exactly: the machinery adds no error of its own."""
    exact = run_experiment(_short(model_error__inertia_scale=1.0,
                                  model_error__coriolis_scale=1.0))
    zero = run_experiment(_short(model_error__inertia_scale=1.0, model_error__coriolis_scale=1.0,
                                 model_error__kind="random", model_error__spread=0.0,
                                 model_error__static_spread=0.0))
    assert zero.metrics["callback"] == "compiled"
    pd.testing.assert_frame_equal(exact.timeseries, zero.timeseries, check_exact=True)


def test_perturbed_model_reaches_the_controller():
    """The controller's M, g and B come from the perturbed model: they differ from the
    plant's by about the spread, and M stays symmetric positive definite."""
    exp = Experiment(_short(model_error__kind="random", model_error__inertia_scale=1.0,
                            model_error__coriolis_scale=1.0))
    d = exp.data
    mujoco.mj_forward(exp.model, d)
    sd = exp.sensed._measure(d)
    ctl = exp.controller
    Mp = ctl.view.terms(sd).M
    from vmsctl.plants.dynamics import mass_matrix

    Mt = mass_matrix(exp.model, d)
    rel = np.abs(np.diag(Mp) - np.diag(Mt)) / np.diag(Mt)
    assert 0.01 < rel.max() < 0.6
    np.linalg.cholesky(Mp)
    from vmsctl.plants.dynamics import ModelView

    gp, gt = ctl.view.terms(sd).g, ModelView(exp.model).terms(d).g
    assert 0 < np.abs(gp - gt).max() < 30  # +-2 % of 156 N per link, COM shifts
    Bp, Bt = ctl.plant.actuator_map(sd), exp.plant.actuator_map(d)
    assert not np.allclose(Bp, Bt) and np.allclose(Bp != 0, Bt != 0)


# ---------------------------------------------------------------------------- sensing
def test_noise_and_delay_are_seeded_and_change_the_run():
    base = dict(model_error__inertia_scale=1.0, model_error__coriolis_scale=1.0)
    clean = run_experiment(_short(**base))
    a = run_experiment(_short(**base, sensing__q_std=0.002, sensing__zeta_std=0.002,
                              sensing__seed=5))
    b = run_experiment(_short(**base, sensing__q_std=0.002, sensing__zeta_std=0.002,
                              sensing__seed=5))
    c = run_experiment(_short(**base, sensing__q_std=0.002, sensing__zeta_std=0.002,
                              sensing__seed=6))
    pd.testing.assert_frame_equal(a.timeseries, b.timeseries, check_exact=True)
    assert not a.timeseries.equals(c.timeseries)
    assert not a.timeseries.equals(clean.timeseries)
    # recorded errors are the true ones: at t = 0 the state is exact, so they agree
    assert a.timeseries["ee_pos_err"].iloc[0] == clean.timeseries["ee_pos_err"].iloc[0]
    d = run_experiment(_short(**base, sensing__delay=20))
    ucols = [k for k in d.timeseries if k.startswith("u_")]
    # the command is the one of 20 steps earlier: for the first 20 steps, the t = 0 one
    first = d.timeseries[d.timeseries["t"] < 0.02 - 1e-9][ucols].to_numpy()
    assert np.all(first == first[0]) and len(first) == 2
    assert not np.array_equal(d.timeseries[ucols].to_numpy()[3], first[0])


# ---------------------------------------------------------------------------- disturbances
def test_waves_have_the_stated_std_and_run_compiled():
    from vmsctl.plants.plant import Plant
    from vmsctl.sim.disturbances import make_disturbance

    p = Plant.load()
    w = make_disturbance(p, "waves", value=2.0, peak_period=8.0, gamma=3.3, seed=1)
    t = np.arange(0.0, 2000.0, 0.25)
    f = np.array([w.paper_force(x) for x in t[::4]])
    assert np.allclose(f.std(axis=0), 2.0, rtol=0.15)
    assert w.compiled_form() is not None
    r = run_experiment(_short(disturbance__kind="waves", disturbance__value=1.0))
    assert r.metrics["callback"] == "compiled" and r.status == "ok"


def test_current_field_varies_opt_wind():
    exp = Experiment(_short(disturbance__kind="current_field", disturbance__current_std=0.05,
                            disturbance__current_period=1.0))
    dist = exp.disturbance
    c = np.array([dist.current_at(t) for t in np.linspace(0, 10, 200)])
    assert c.std(axis=0).min() > 0.01
    r = exp.run()
    assert r.status == "ok"
    assert np.allclose(exp.model.opt.wind, dist.current_at(r.metrics["n_steps"] * 0.001 - 0.001))


# ---------------------------------------------------------------------------- rank rules
def _crossing_decompositions(rule: str, scales):
    from conftest import load_plant, random_state

    plant = load_plant("aiauv")
    d = random_state(plant, 11)
    m = plant.model
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    rng = np.random.default_rng(0)
    J = rng.standard_normal((8, m.nv))
    out = []
    for s in scales:  # task 1's second row shrinks towards the first: sigma_2 crosses tol
        Js = J.copy()
        Js[1] = Js[0] + s * J[1]
        out.append(decompose(Js, [2, 6], M, 0.01, rule=rule))
    return out


@pytest.mark.parametrize("rule", ["damped", "smooth"])
def test_continuous_rank_rules(rule):
    scales = np.linspace(0.0, 0.04, 161)
    decs = _crossing_decompositions(rule, scales)
    hard = _crossing_decompositions("hard", scales)
    sig = np.array([dd.singular_values[0][1] for dd in decs])
    assert sig.min() < 0.005 and sig.max() > 0.02  # the sweep crosses the cut-off
    def jump(ds):
        return max(np.abs(a.Jbar_pinv - b.Jbar_pinv).max() for a, b in zip(ds[:-1], ds[1:],
                                                                            strict=True))

    assert jump(hard) > 10 * jump(decs)  # hard jumps at the cut-off, the rule does not
    for dd in decs:
        P = dd.proj
        assert np.allclose(P, P.T, atol=1e-12)
        ev = np.linalg.eigvalsh(P[:2, :2])
        assert ev.min() > -1e-12 and ev.max() < 1 + 1e-12
        assert np.array_equal(dd.ranks[:1], [int(np.sum(dd.singular_values[0] >= 0.01))])
    if rule == "smooth":  # outside the band it is the hard rule
        for s, dh, ds in zip(sig, hard, decs, strict=True):
            if s > 0.0155 or s < 0.0045:
                np.testing.assert_allclose(ds.Jbar_pinv, dh.Jbar_pinv, rtol=1e-9, atol=1e-9)
    # what is given up: inside the band Jbar Jbar^+ is not a projector
    mid = decs[int(np.argmin(np.abs(sig - 0.01)))]
    assert np.abs(mid.proj @ mid.proj - mid.proj).max() > 0.05
    assert activation(np.array([0.0, 0.01, 1.0]), 0.01, rule)[1] == pytest.approx(0.5)


def test_rank_rule_runs_in_closed_loop():
    r = run_experiment(_short(controller__rank_rule="smooth", duration=0.05))
    assert r.status == "ok" and r.metrics["callback"] == "compiled"


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("key,value,needle", [
    ("model_error__spread", -0.1, "model_error.spread=-0.1"),
    ("sensing__q_std", -1.0, "sensing.q_std=-1.0"),
    ("sensing__zeta_std", [0.1, -0.1], "sensing.zeta_std="),
    ("sensing__delay", -1, "sensing.delay=-1"),
    ("controller__rank_rule", "soft", "controller.rank_rule='soft'"),
])
def test_bad_input_is_a_config_error(key, value, needle):
    with pytest.raises(ConfigError, match=needle.replace("[", r"\[").replace(".", r"\.")):
        Experiment(_short(**{key: value}))


def test_bad_input_cli_one_line_exit_2():
    r = _cli(["model_error=random", "model_error.spread=-0.5"])
    assert r.returncode == 2
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert lines == ["vmsctl: error: ConfigError: model_error.spread=-0.5 is invalid: expected "
                     "a relative spread in [0, 1) (0.4 = +-40 %; every factor must stay "
                     "positive)"]


def test_aggregating_a_grid_without_cells_is_one_line_exit_2(tmp_path, capsys):
    from benchmarks.sweep.robustness import main

    assert main([str(tmp_path), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "grid has no cells" in err[0]
    assert main([str(tmp_path), "--kind", "nosuch"]) == 2


# ---------------------------------------------------------------------------- the studies
GRID = ["-m", "experiment=robustness", "controller=standard,csma",
        "model_error.inertia_scale=1.0,1.8", "disturbance.value=0,1,2",
        "scenario.duration=1.0", "scenario.transient=0.5", "scenario.offset=[0,0,0]"]


def test_robustness_sweep_shape_physics_and_resume_after_kill(tmp_path):
    """A tiny grid (2 laws x 2 model errors x 3 disturbances, 1 s runs), killed with SIGKILL
    after three cells, re-run: the finished cells are skipped (files untouched), the rest
    run, and the outputs have the grid's shape; for each law and model error the mean error
    does not decrease with the disturbance (1 % slack: the runs are deterministic)."""
    args = [*GRID, f"hydra.sweep.dir={tmp_path}"]
    p = subprocess.Popen([sys.executable, "-m", "benchmarks.run", *args], cwd=ROOT, env=_env(),
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.perf_counter()
    try:
        while (len(list(tmp_path.glob("*/metrics.json"))) < 3 and p.poll() is None
               and time.perf_counter() - t0 < 200):
            time.sleep(0.05)
        assert p.poll() is None, "the sweep ended before it could be killed"
        os.kill(p.pid, signal.SIGKILL)
    finally:
        p.wait()
    done = {f.parent.name: f.read_bytes() for f in tmp_path.glob("*/metrics.json")}
    assert 3 <= len(done) < 12 and not (tmp_path / "robustness.csv").exists()
    r = _cli(args)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    skipped = sorted(Path(x.split("-> ")[-1]).name for x in r.stdout.splitlines()
                     if "] skip (result exists" in x)
    assert skipped == sorted(done)
    for n, b in done.items():
        assert (tmp_path / n / "metrics.json").read_bytes() == b
    cells = pd.read_csv(tmp_path / "robustness.csv")
    assert len(cells) == 12 and set(cells.controller) == {"standard", "csma"}
    assert sorted(cells.model_error.unique()) == pytest.approx([0.0, 0.8])
    assert sorted(cells.disturbance.unique()) == [0.0, 1.0, 2.0]
    assert (cells.runs == 1).all() and (cells.diverged_fraction == 0).all()
    for (_, _), g in cells.groupby(["controller", "model_error"]):
        e = g.sort_values("disturbance").pos_mean_cm.to_numpy()
        assert np.all(np.diff(e) >= -0.01 * e[:-1]), e
        o = g.sort_values("disturbance").ori_mean.to_numpy()
        assert o[-1] > 2 * o[0]  # the disturbance shows in the orientation
    mg = pd.read_csv(tmp_path / "margins.csv")
    assert list(mg.controller) == ["standard", "csma"]
    assert {"f_margin_at_e=0", "e_margin_at_f=1", "sliding_f_ee_ori"} <= set(mg.columns)
    assert math.isnan(mg.set_index("controller").loc["standard", "sliding_f_ee_ori"])
    # the paper's f = 1 already violates K'_s >= |Jbar^+T f| on the ee orientation rows
    assert 0.5 < mg.set_index("controller").loc["csma", "sliding_f_ee_ori"] < 1
    md = (tmp_path / "robustness.md").read_text().splitlines()
    assert sum(ln.startswith("| standard") or ln.startswith("| csma") for ln in md) == 12
    assert "\\toprule" in (tmp_path / "robustness.tex").read_text()
    margins = (tmp_path / "margins.md").read_text()
    assert "| standard" in margins and "| csma" in margins and "nan" not in margins
    assert "| -" in margins  # standard has no sliding term: its sliding_f_* are "-"
    # one panel per law on the viridis scale: both ends of the colour bar are drawn
    png_colours(tmp_path / "heatmap.png", ["#440154", "#fde725"], min_pixels=50)
    assert pdf_pages(tmp_path / "heatmap.pdf") == 1


def test_montecarlo_is_bit_reproducible_and_launcher_independent(tmp_path):
    """Two seeds through the joblib launcher (separate worker processes) equal the same
    configs run in this process, bit for bit."""
    r = _cli(["-m", "experiment=montecarlo", "controller=csma", "seed=3,4",
              "scenario.duration=0.3", "scenario.transient=0.1", "hydra/launcher=joblib",
              f"hydra.sweep.dir={tmp_path}"])
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    summ = pd.read_csv(tmp_path / "montecarlo.csv")
    assert list(summ.controller) == ["csma"] and int(summ.runs[0]) == 2
    pdf_pages(tmp_path / "montecarlo.pdf")
    png_colours(tmp_path / "montecarlo.png", ["k"], min_pixels=20)
    runs = {json.loads((d / "metrics.json").read_text())["provenance"]["config"]["seed"]: d
            for d in tmp_path.iterdir() if (d / "metrics.json").is_file()}
    assert sorted(runs) == [3, 4]
    for seed in (3, 4):
        cfg = json.loads((runs[seed] / "metrics.json").read_text())["provenance"]["config"]
        assert cfg["model_error"]["kind"] == "random" and cfg["sensing"]["seed"] == seed
        from benchmarks.sweep.robustness import _drop_none  # metrics.json: inf -> null

        mine = run_experiment(_drop_none({k: v for k, v in cfg.items() if k != "resume"}))
        with gzip.open(runs[seed] / "timeseries.csv.gz") as fh:
            assert fh.read() == mine.timeseries.to_csv(index=False).encode()  # bit for bit
    a = pd.read_csv(runs[3] / "timeseries.csv.gz")
    b = pd.read_csv(runs[4] / "timeseries.csv.gz")
    assert not a.equals(b)  # the seed matters
