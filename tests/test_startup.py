"""Issue 17's start-up work: what it shares and skips must not change a result.

- The jobs of a basic-launcher multirun share one process (imports, the compiled callback,
  provenance's git/version look-ups): their files equal those of separate processes, bit for
  bit (the time series) and key for key (metrics.json but for timings and where it ran).
- The compiled stage comes from numba's own cache (``numba.cfunc(cache=True)``,
  :mod:`vmsctl._numba_cache`; issue 25 removed the loads through numba's internals), and the
  compiled run equals the Python one bit for bit.
- A job validates against ConfigStore's schema copy; provenance's git look-ups run at once.
"""

from __future__ import annotations

import gzip
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from cli_env import warnings_env

ROOT = Path(__file__).resolve().parent.parent
ARGS = ["scenario.duration=0.3", "scenario.transient=0.1", "quiet=true"]
#: keys of metrics.json that name the run's timing or place, not its result
_PLACE = ("wall_time", "rtf", "first_step_s", "provenance", "output_dir", "overrides")


def _cli(args):
    env = {k: v for k, v in os.environ.items()
           if k not in ("HYDRA_FULL_ERROR", "VMSCTL_NO_RESUME", "MUJOCO_GL")}
    env = warnings_env(env)
    r = subprocess.run([sys.executable, "-m", "benchmarks.run", *args], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return r


def _result(d: Path) -> tuple[dict, bytes]:
    m = json.loads((d / "metrics.json").read_text())
    with gzip.open(d / "timeseries.csv.gz") as fh:
        return {k: v for k, v in m.items() if k not in _PLACE}, fh.read()


def test_multirun_jobs_equal_separate_processes(tmp_path):
    laws = ("smc", "csma")
    _cli(["-m", f"controller={','.join(laws)}", *ARGS, f"hydra.sweep.dir={tmp_path / 'sweep'}",
          "+hydra.callbacks.aggregate.figures=false"])
    for i, law in enumerate(laws):
        _cli([f"controller={law}", *ARGS, f"hydra.run.dir={tmp_path / law}"])
        swept, alone = _result(tmp_path / "sweep" / str(i)), _result(tmp_path / law)
        assert swept[0]["controller"] == law and swept[0]["callback"] == "compiled"
        assert swept[0] == alone[0]
        assert swept[1] == alone[1] and len(swept[1]) > 1000


def test_the_cached_stage_runs_bit_for_bit(tmp_path):
    """In a fresh process the compiled stage comes from numba's cache (a cache hit, no
    compile), and its run equals the Python callback's bit for bit (the same check as
    tests/test_compiled_callback.py, here on a cache load)."""
    code = (
        "import sys, json\n"
        "from vmsctl.sim import compiled_callback as _callback\n"
        "st = _callback._stage_cfunc()\n"
        "print(json.dumps([type(st).__name__, st.cache_hits, bool(st.address)]))\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout.strip().splitlines()[-1]) == ["CFunc", 1, True]
    for compiled in ("true", "false"):
        _cli(["controller=csma", *ARGS, f"sim.compiled={compiled}",
              f"hydra.run.dir={tmp_path / compiled}"])
    (mc, tc), (mp, tp) = _result(tmp_path / "true"), _result(tmp_path / "false")
    assert (mc.pop("callback"), mp.pop("callback")) == ("compiled", "python")
    assert mc == mp and tc == tp


def test_cached_cfunc_compiles_on_a_miss_then_loads_from_the_cache(tmp_path):
    """A cache miss (a fresh function: as after any kernel edit) compiles and saves through
    numba's decorator; the next load is a cache hit; both run."""
    import ctypes
    import importlib.util

    import numba

    from vmsctl._numba_cache import cached_cfunc

    src = tmp_path / "tiny_cfunc.py"
    src.write_text("def f(a, b):\n    return a * b + 1.0\n")

    def load():
        spec = importlib.util.spec_from_file_location("tiny_cfunc", src)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        sig = numba.types.float64(numba.types.float64, numba.types.float64)
        return cached_cfunc(mod.f, sig)

    first, second = load(), load()
    assert first.cache_hits == 0 and second.cache_hits == 1
    assert list((tmp_path / "__pycache__").glob("tiny_cfunc.f-*.nbi"))
    proto = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_double, ctypes.c_double)
    assert proto(first.address)(2.0, 3.0) == proto(second.address)(2.0, 3.0) == 7.0


def test_the_validation_schema_is_the_stored_one_or_converted(monkeypatch):
    """benchmarks.run validates against ConfigStore's copy of ``config_schema`` (no second
    dataclass conversion per job) where that is ExperimentConf's; else it converts."""
    import types

    from hydra.core.config_store import ConfigStore
    from omegaconf import OmegaConf

    import benchmarks.run as run
    from vmsctl.config import ExperimentConf

    want = OmegaConf.structured(ExperimentConf)
    got = run._schema()
    assert OmegaConf.get_type(got) is ExperimentConf and got is not run._schema()
    assert OmegaConf.to_yaml(got) == OmegaConf.to_yaml(want) and got._metadata == want._metadata
    other = types.SimpleNamespace(node=OmegaConf.create({"seed": "not the schema"}))
    monkeypatch.setattr(ConfigStore, "load", lambda self, config_path: other)
    assert OmegaConf.to_yaml(run._schema()) == OmegaConf.to_yaml(want)

    def missing(self, config_path):
        raise KeyError(config_path)

    monkeypatch.setattr(ConfigStore, "load", missing)
    assert OmegaConf.get_type(run._schema()) is ExperimentConf


@pytest.mark.parametrize("overrides", [
    ["controller=csma"], ["controller=sta", "plant=uvms", "scenario=uvms"],
    ["controller=osc", "plant=space", "scenario=space", "sim.record_every=5", "disturbance=waves"],
    ["controller=smc", "model_error=none", "disturbance=none", "sensing=noisy"],
])
def test_the_validated_merge_is_the_experiment_config(overrides):
    """A job converts its validation's merge onto the schema (one merge per job, not two):
    the same ExperimentConf as converting the resolved container itself."""
    from hydra import compose, initialize_config_dir

    import benchmarks
    import benchmarks.run as run
    from vmsctl.sim.experiment import to_conf

    with initialize_config_dir(str(benchmarks.CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    container = run._resolve(cfg)
    assert to_conf(run._validate(container)) == to_conf(container)


def test_git_look_ups_at_once_give_what_one_by_one_give(tmp_path, monkeypatch):
    """provenance's four git commands run at the same time: the outputs of one at a time
    (a failing command and a missing git give None)."""
    from vmsctl import provenance

    cmds = [("rev-parse", "HEAD"), ("status", "--porcelain", "--untracked-files=no"),
            ("ls-files", "--others", "--exclude-standard"), ("no-such-git-command",)]
    assert provenance._git_many(*cmds) == [provenance._git(*c) for c in cmds]
    assert provenance._git_many(("no-such-git-command",)) == [None]
    monkeypatch.setenv("PATH", str(tmp_path))  # no git on the path
    assert provenance._git_many(*cmds) == [None] * 4 == [provenance._git(*c) for c in cmds]
