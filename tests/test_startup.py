"""Issue 17's start-up work: what it shares and skips must not change a result.

- The jobs of a basic-launcher multirun share one process (imports, the compiled callback,
  provenance's git/version look-ups): their files equal those of separate processes, bit for
  bit (the time series) and key for key (metrics.json but for timings and where it ran).
- Hydra composes once: ``Hydra.get_mode`` is answered without composing only where nothing can
  set ``hydra.mode``, and restored after (:mod:`benchmarks._hydra_fast`).
- numba's cache is loaded the light way (:mod:`vmsctl._numba_cache`: no context refresh, no
  import of numba.np.* for environments, scipy's Cython BLAS/LAPACK without scipy.linalg's
  ``__init__``), each fallback run too, the compiled run equal to the Python one bit for bit.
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


def test_compose_once_only_where_nothing_sets_the_mode(monkeypatch):
    from hydra._internal.hydra import Hydra

    import benchmarks._hydra_fast as hf

    original = Hydra.get_mode
    assert not hf.config_may_set_mode(["controller=csma", "-m"])
    for argv in (["hydra.mode=MULTIRUN"], ["+hydra.searchpath=[file:///x]"], ["-cd", "/x"],
                 ["--config-dir=/x"]):
        assert hf.config_may_set_mode(argv), argv
        with hf.compose_once(argv):
            assert Hydra.get_mode is original
    with hf.compose_once(["controller=csma"]):
        assert Hydra.get_mode is not original
        assert Hydra.get_mode(None, "config", ["controller=csma"]) is None
    assert Hydra.get_mode is original
    with pytest.raises(RuntimeError), hf.compose_once([]):
        raise RuntimeError
    assert Hydra.get_mode is original


def test_a_mode_key_in_a_config_file_means_compose_twice(tmp_path, monkeypatch):
    import benchmarks
    import benchmarks._hydra_fast as hf

    (tmp_path / "experiment").mkdir()
    (tmp_path / "experiment" / "x.yaml").write_text("# mode: a comment\nseed: 1\n")
    monkeypatch.setattr(benchmarks, "CONF_DIR", tmp_path)
    assert not hf.config_may_set_mode([])
    (tmp_path / "experiment" / "y.yaml").write_text("hydra:\n  mode: MULTIRUN\n")
    assert hf.config_may_set_mode([])


def test_a_checked_sweep_config_is_handed_to_the_launcher_once(monkeypatch):
    """The sweeper's check composes each job; the launcher's next call for the same job gets
    that composition (unchanged, once: duplicates each get their own); any other composes."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra.plugins.sweeper import Sweeper
    from omegaconf import OmegaConf

    import benchmarks._hydra_fast as hf

    calls = []

    def fake_load(self, master_config, sweep_overrides):
        calls.append(tuple(sweep_overrides))
        return {"overrides": tuple(sweep_overrides), "n": len(calls)}

    monkeypatch.setattr(ConfigLoaderImpl, "load_sweep_config", fake_load)
    master = OmegaConf.create({"hydra": {"overrides": {"hydra": []},
                                         "job": {"config_name": "config"}}})
    loader = object.__new__(ConfigLoaderImpl)

    class _Sweeper:
        hydra_context = None
        config_loader = loader
        config = master

    batch = [["a=1"], ["a=2"], ["a=1"]]
    with hf.sweep_configs_composed_once():
        Sweeper.validate_batch_is_legal(_Sweeper(), batch)
        assert len(calls) == 3
        got = [ConfigLoaderImpl.load_sweep_config(loader, master, list(o))
               for o in [*batch, ["a=1"]]]
        other = OmegaConf.create({"hydra": {"overrides": {"hydra": []},
                                            "job": {"config_name": "config"}}})
        ConfigLoaderImpl.load_sweep_config(loader, other, ["a=2"])  # another master: composes
    assert [g["n"] for g in got] == [1, 2, 3, 4] and len(calls) == 5
    assert ConfigLoaderImpl.load_sweep_config is fake_load
    assert Sweeper.validate_batch_is_legal.__module__ == "hydra.plugins.sweeper"


def test_config_files_parsed_once_compose_what_hydra_composes(tmp_path):
    """A sweep's compositions with the config files kept (``config_files_parsed_once``) are
    Hydra's own, key for key and flag for flag; a kept file is read again once it changed; a
    composition cannot change what the next one gets; all is restored after."""
    import shutil
    import time

    from hydra import compose, initialize_config_dir
    from hydra._internal.core_plugins.file_config_source import FileConfigSource
    from omegaconf import OmegaConf

    import benchmarks
    import benchmarks._hydra_fast as hf

    conf = tmp_path / "conf"
    shutil.copytree(benchmarks.CONF_DIR, conf)
    jobs = [["experiment=table2", f"controller={c}"] for c in ("standard", "csma", "smc")]
    jobs += [["controller=sta", "plant=uvms", "scenario=uvms"], ["controller=csma"]]

    def composed(overrides):
        cfg = compose("config", overrides=overrides, return_hydra_config=True)
        return OmegaConf.to_yaml(cfg), OmegaConf.is_struct(cfg), OmegaConf.is_readonly(cfg)

    with initialize_config_dir(str(conf), version_base="1.3"):
        want = [composed(o) for o in jobs]
        load = FileConfigSource.load_config
        with hf.config_files_parsed_once():
            got = [composed(o) for o in jobs]
            cfg = compose("config", overrides=["controller=csma"])
            cfg.controller.name = "changed by a job"  # not what the next composition gets
            assert composed(["controller=csma"]) == want[-1]
            paper = conf / "scenario" / "paper.yaml"
            time.sleep(0.01)
            paper.write_text(paper.read_text().replace("duration: 20.0", "duration: 21.0"))
            assert compose("config").scenario.duration == 21.0
        assert FileConfigSource.load_config is load
    assert got == want


def test_the_light_cache_load_runs_the_cached_stage_bit_for_bit(tmp_path):
    """In a fresh process the compiled stage comes from numba's cache without numba's context
    refresh (vmsctl.sim.compiled_callback._cached_cfunc), and its run equals the Python callback's
    bit
    for bit (the same check as tests/test_compiled_callback.py, here on the light load)."""
    code = (
        "import sys, json\n"
        "from vmsctl import _callback\n"
        "st = _callback._stage_cfunc()\n"
        "print(json.dumps([type(st).__name__, st._cache_hits, bool(st.address),\n"
        "                  'numba.typed.typedlist' in sys.modules]))\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout.strip().splitlines()[-1]) == ["CFunc", 1, True, False]
    for compiled in ("true", "false"):
        _cli(["controller=csma", *ARGS, f"sim.compiled={compiled}",
              f"hydra.run.dir={tmp_path / compiled}"])
    (mc, tc), (mp, tp) = _result(tmp_path / "true"), _result(tmp_path / "false")
    assert (mc.pop("callback"), mp.pop("callback")) == ("compiled", "python")
    assert mc == mp and tc == tp


def test_cached_cfunc_compiles_on_a_miss_then_loads_light(tmp_path):
    """A cache miss (a fresh function: as after any kernel edit) compiles and saves through
    numba's decorator; the next process-equivalent load is the light one; both run."""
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
    assert first._cache_hits == 0 and second._cache_hits == 1
    assert list((tmp_path / "__pycache__").glob("tiny_cfunc.f-*.nbi"))
    proto = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_double, ctypes.c_double)
    assert proto(first.address)(2.0, 3.0) == proto(second.address)(2.0, 3.0) == 7.0


#: run in a fresh process by the light-load tests below: the CSMA job compiled (the stage
#: from the light load, the bandwidth diagnostic's decomposition kernel: LAPACK), the cached
#: decomposition kernel against its numpy twin, a later real scipy.linalg, then the Python
#: callback on the same config; prints what was imported and what was equal
_LIGHT_PROBE = r"""
import json, sys
MODE = sys.argv[1]
import importlib.machinery
import numba.core.environment
from vmsctl import _numba_cache as nc
if MODE == "widths-differ":
    nc.lapack_widths_match = lambda: False
elif MODE == "no-extension-file":
    importlib.machinery.EXTENSION_SUFFIXES[:] = [".no-such-suffix"]
import numpy as np
from vmsctl import kernels as K
from vmsctl.config import ExperimentConf
from vmsctl.kernels.decompose import _decompose_py
from vmsctl.sim.experiment import Experiment

c = ExperimentConf()
c.quiet = True
c.controller.name = "csma"
c.scenario.duration, c.scenario.transient = 0.3, 0.1
fast = Experiment(c).run()
rng = np.random.default_rng(1)
A = rng.standard_normal((8, 8))
J, M, dims = rng.standard_normal((6, 8)), A @ A.T + 8 * np.eye(8), np.array([3, 3])
got = K.decompose_kernel(J, dims, M, 1e-9, dims.copy(), False)
seen = {m: m in sys.modules for m in ("numba.np.linalg", "numba.np.arrayobj", "scipy.linalg",
                                       *nc.CYTHON_LINALG)}
want = _decompose_py(J, dims, M, 1e-9, dims.copy(), False)  # its helpers compile: after
close = all(np.allclose(g, w, rtol=0, atol=1e-10) for g, w in zip(got, want))
import scipy.linalg
from scipy.optimize import lsq_linear
attached = all(getattr(scipy.linalg, n.rpartition(".")[2], None) is sys.modules[n]
               for n in nc.CYTHON_LINALG)
bounded = lsq_linear(np.eye(2), np.ones(2), bounds=(0, 0.5)).x.tolist()
c.sim.compiled = False
slow = Experiment(c).run()
vol = ("wall_time", "rtf", "first_step_s", "callback")
def key(m):  # NaN == NaN, as in metrics.json
    return json.dumps({k: v for k, v in m.items() if k not in vol}, sort_keys=True, default=str)
same = key(fast.metrics) == key(slow.metrics) and fast.series.to_csv() == slow.series.to_csv()
print(json.dumps({"callback": [fast.metrics["callback"], slow.metrics["callback"]],
                  "close": bool(close), "seen": seen, "attached": attached,
                  "bounded": bounded, "same": same,
                  "rebuild_restored": numba.core.environment._rebuild_env.__module__}))
"""


def _light_probe(mode: str) -> dict:
    r = subprocess.run([sys.executable, "-c", _LIGHT_PROBE, mode], cwd=ROOT, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("mode", ["light", "widths-differ", "no-extension-file"])
def test_light_load_without_numba_np_and_scipy_linalg_runs_bit_for_bit(mode):
    """The light load rebuilds numba's own environments without importing their modules and
    takes BLAS/LAPACK from scipy's Cython modules loaded without scipy.linalg's __init__
    (vmsctl._numba_cache). Each fallback (the BLAS widths differ: numba's own rebuild and
    check; no extension file: scipy.linalg imported by numba's C helper at the first LAPACK
    call) runs too. Every mode: the compiled CSMA run equals the Python callback bit for bit,
    the cached LAPACK kernel its numpy twin, and a later real scipy.linalg works."""
    got = _light_probe(mode)
    assert got["callback"] == ["compiled", "python"] and got["same"] and got["close"]
    assert got["attached"] and got["bounded"] == pytest.approx([0.5, 0.5], abs=1e-9)
    assert got["rebuild_restored"] == "numba.core.environment"
    seen = got["seen"]
    assert seen["numba.np.linalg"] == seen["numba.np.arrayobj"] == (mode == "widths-differ")
    assert seen["scipy.linalg"] == (mode != "light")  # widths differ: numba.np.linalg's
    assert all(seen[n] for n in ("scipy.linalg.cython_blas", "scipy.linalg.cython_lapack"))


def test_lazy_environments_fall_back_where_numba_differs(monkeypatch):
    """Where numba's environment module lacks what the lazy rebuild uses, numba's own rebuild
    stays (the context yields False and patches nothing)."""
    import numba.core.environment as env_mod

    from vmsctl import _numba_cache as nc

    original = env_mod._rebuild_env
    with nc.lazy_numba_environments() as lazy:
        assert lazy is nc.lapack_widths_match()
        assert (env_mod._rebuild_env is not original) is lazy
    assert env_mod._rebuild_env is original
    monkeypatch.delattr(env_mod, "lookup_environment")
    with nc.lazy_numba_environments() as lazy:
        assert lazy is False and env_mod._rebuild_env is original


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


_NRT_PROBE = r"""
import json, sys
from pathlib import Path
import numpy as np
from vmsctl import _numba_cache as nc
nc.CACHE_DIR = Path(sys.argv[1])
from vmsctl import kernels as K
from vmsctl.sim import compiled_callback as _callback
calls = []
init = nc.init_runtime
nc.init_runtime = lambda ctx: calls.append(init(ctx)) or calls[-1]
st = _callback._stage_cfunc()
import numba.core.runtime.nrt as nrt
rng = np.random.default_rng(3)
A = rng.standard_normal((8, 8))
out = K.decompose_kernel(rng.standard_normal((6, 8)), np.array([3, 3]), A @ A.T + 8 * np.eye(8),
                         1e-9, np.array([3, 3]), False)  # allocates: NRT incref/decref
print(json.dumps([calls, st._cache_hits, bool(nrt.rtsys._init),
                  [a.tobytes().hex() for a in out[:3]],
                  sorted(p.name.split(".")[0] for p in nc.CACHE_DIR.glob("*.nbo"))]))
"""


def test_the_runtime_comes_from_its_cache_after_a_miss_and_past_a_broken_file(tmp_path):
    """numba's compiled runtime (NRT) is compiled and cached on a miss, loaded from the cache
    by the next process, and compiled again past a broken cache file; the cached stage and an
    allocating kernel run the same in all three."""
    import vmsctl._numba_cache as nc

    def probe():
        r = subprocess.run([sys.executable, "-c", _NRT_PROBE, str(tmp_path)], cwd=ROOT,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-3000:]
        return json.loads(r.stdout.strip().splitlines()[-1])

    miss = probe()
    (cached,) = tmp_path.glob("numba_nrt.*.nbo")
    hit = probe()
    cached.write_bytes(b"not a pickle")
    broken = probe()  # compiled by numba's own initialize; the broken file removed
    assert [miss[0], hit[0], broken[0]] == [[False], [True], [False]]
    assert miss[1:3] == hit[1:3] == broken[1:3] == [1, True] and miss[3] == hit[3] == broken[3]
    assert miss[4] == hit[4] == ["numba_nrt"] and broken[4] == []
    assert nc.CACHE_DIR.name == "__pycache__"


_LINK_PROBE = r"""
import contextlib, hashlib, json, sys
from pathlib import Path
import numba
import numpy as np
from vmsctl import _numba_cache as nc
nc.CACHE_DIR = Path(sys.argv[1])
if sys.argv[2] == "numba":
    nc.lazy_shared_modules = contextlib.nullcontext
from numba.core import registry
from vmsctl import kernels as K
from vmsctl.sim import compiled_callback as _callback
st = _callback._stage_cfunc()
ints = np.zeros(3, dtype=np.int64)
ok = nc.load_cached_overload(K.decompose_kernel, (np.zeros((12, 14)), ints,
                                                  np.zeros((14, 14)), 0.0, ints, True))
names = sorted(registry.cpu_target.target_context.codegen()._engine._defined_symbols)
dk = K.decompose_kernel

@numba.njit
def caller(J, dims, M):  # a new compile linking the loaded library (and the runtime's)
    out = dk(J, dims, M, 1e-9, dims.copy(), False)
    return out[0].sum() + out[1].sum()

rng = np.random.default_rng(0)
A = rng.standard_normal((8, 8))
J, M, d = rng.standard_normal((6, 8)), A @ A.T + 8 * np.eye(8), np.array([3, 3])
direct = dk(J, d, M, 1e-9, d.copy(), False)
linked = sys.argv[3] == "link" and bool(caller(J, d, M) == direct[0].sum() + direct[1].sum())
print(json.dumps([ok, st._cache_hits, hashlib.sha1("\n".join(names).encode()).hexdigest(),
                  len(names), linked,
                  len(list(nc.CACHE_DIR.glob("numba_symbols.*.json")))]))
"""


def test_cached_libraries_load_without_their_bitcode_as_numba_loads_them(tmp_path):
    """The loaded libraries define the same symbols whether their bitcode is parsed (numba's
    rebuild: the first process, which caches the names; or with the lazy load switched off)
    or not (the next process); a new compile links them either way; a broken names file is
    numba's rebuild again and is rewritten."""
    def probe(mode, link=""):
        r = subprocess.run([sys.executable, "-c", _LINK_PROBE, str(tmp_path), mode, link],
                           cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-3000:]
        return json.loads(r.stdout.strip().splitlines()[-1])

    first, lazy, numba_own = probe("lazy"), probe("lazy", "link"), probe("numba")
    assert first[:4] == lazy[:4] == numba_own[:4] and first[:2] == [True, 1] and lazy[4]
    assert first[3] > 100 and lazy[5] >= first[5] >= 2  # stage, decomposition (+ runtime)
    for f in tmp_path.glob("numba_symbols.*.json"):
        f.write_text("{not json")
    assert probe("lazy")[:4] == first[:4]
    assert all(isinstance(json.loads(f.read_text()), list)
               for f in tmp_path.glob("numba_symbols.*.json"))
