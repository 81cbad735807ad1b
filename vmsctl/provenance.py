"""Provenance of a result file: what produced it, from which code, on which machine.

Every ``metrics.json`` the harness writes carries ``provenance = collect(...)`` (DESIGN.md,
"Conventions"): the resolved configuration and its hash, the package version and git commit,
the MuJoCo / numpy / Python / Hydra versions, the platform, the seed, the wall time and a
timestamp. Two runs with the same ``config_sha256``, ``git.commit`` (not dirty) and versions
are the same experiment.

The hash covers the experiment only: the top-level keys in :data:`HASH_EXCLUDED_KEYS`
(``hydra``: Hydra's runtime settings, ``quiet``: console output, ``resume``: the harness's
resume switch, ``tracking``: where a job is logged, :mod:`benchmarks.tracking`) are left out,
so ``quiet=true`` or another output dir gives the same hash; the recorded ``config`` keeps
them. ``benchmarks.run`` uses the hash to resume a sweep.

The code is identified by :func:`code_hash` (``code_sha256``: the sources a job runs, the
files of :data:`CODE_FILES` under the project root, by relative path and content) and
:func:`mjcf_hash` (``mjcf_sha256``: the bytes of the plant's MJCF file). Unlike the git commit
they also see uncommitted edits, and they ignore edits elsewhere (docs, tests, other
benchmarks). Resume re-uses a result only where both equal the running code's.
"""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import json
import math
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["collect", "config_hash", "experiment_config", "canonical_json", "jsonable",
           "git_info", "versions",
           "HASH_EXCLUDED_KEYS", "CODE_FILES", "code_hash", "mjcf_hash"]

#: top-level keys that do not change the experiment and are left out of :func:`config_hash`
HASH_EXCLUDED_KEYS = ("hydra", "quiet", "resume", "tracking")

PROJECT_ROOT = Path(__file__).resolve().parent.parent


def _jsonable(x: Any) -> Any:
    """``x`` with tuples as lists, non-finite floats as None and unknown objects as str."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, bool) or x is None or isinstance(x, int | str):
        return x
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    try:  # numpy scalars
        return _jsonable(x.item())
    except AttributeError:
        return str(x)


#: public name of :func:`_jsonable` (the job files' writer uses it)
jsonable = _jsonable


def canonical_json(obj: Any) -> str:
    """Sorted keys, no whitespace, UTF-8 as is: equal configs give equal strings."""
    return json.dumps(_jsonable(obj), sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                      allow_nan=False)


def experiment_config(cfg_container: dict) -> dict:
    """``cfg_container`` without the top-level keys of :data:`HASH_EXCLUDED_KEYS`."""
    return {k: v for k, v in cfg_container.items() if k not in HASH_EXCLUDED_KEYS}


def config_hash(cfg_container: dict) -> str:
    """sha256 (hex) of :func:`canonical_json` of :func:`experiment_config` of the resolved
    config: equal experiments give equal hashes whatever their output settings."""
    return hashlib.sha256(canonical_json(experiment_config(cfg_container)).encode("utf-8")
                          ).hexdigest()


#: glob patterns (relative to the project root) of the sources :func:`code_hash` covers: the
#: package and the harness module a job runs (configs are covered by the config hash)
CODE_FILES = ("vmsctl/**/*.py", "benchmarks/__init__.py", "benchmarks/run.py")


@functools.lru_cache(maxsize=8)
def code_hash(root: str | Path = PROJECT_ROOT, patterns: tuple[str, ...] = CODE_FILES) -> str:
    """sha256 (hex) of the files matching ``patterns`` under ``root``: each file's relative
    path and content, in sorted order (``__pycache__`` left out). Cached per process: the
    code a process imported does not change while it runs."""
    root = Path(root)
    files = sorted({f for pat in patterns for f in root.glob(pat)
                    if f.is_file() and "__pycache__" not in f.parts})
    h = hashlib.sha256()
    for f in files:
        rel = f.relative_to(root).as_posix().encode("utf-8")
        data = f.read_bytes()
        h.update(b"%d:%s%d:" % (len(rel), rel, len(data)))
        h.update(data)
    return h.hexdigest()


def mjcf_hash(cfg_container: dict) -> str | None:
    """sha256 (hex) of the plant's MJCF file (``plant.mjcf``, resolved as
    :func:`vmsctl.simulate.resolve_mjcf` does), or None where it names no readable file."""
    path = (cfg_container.get("plant") or {}).get("mjcf") if isinstance(cfg_container, dict) \
        else None
    if not isinstance(path, str):
        return None
    p = Path(path).expanduser()
    if not p.is_file() and not p.is_absolute():
        p = PROJECT_ROOT / path
    try:
        return hashlib.sha256(p.read_bytes()).hexdigest()
    except OSError:
        return None


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(PROJECT_ROOT), *args], capture_output=True,
                             text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def git_info() -> dict | None:
    """``{commit, dirty, untracked}`` of the checkout this vmsctl was imported from, or None if
    it is not a git checkout (e.g. installed from a wheel) or git is unavailable. Asked once
    per process (four git commands), like :func:`code_hash`: the jobs of a basic-launcher
    sweep share it.

    ``dirty``: tracked files differ from ``commit``; ``untracked``: number of untracked,
    non-ignored files (they may matter too, e.g. a new config file)."""
    info = _git_info()
    return None if info is None else dict(info)


def _git_many(*commands: tuple[str, ...]) -> list[str | None]:
    """:func:`_git` of each of ``commands``, the git processes run at the same time (a job's
    four look-ups take one's wall time where a core is free); the same outputs."""
    procs: list = []
    for args in commands:
        try:
            procs.append(subprocess.Popen(["git", "-C", str(PROJECT_ROOT), *args],
                                          stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                          text=True))
        except (OSError, subprocess.SubprocessError):
            procs.append(None)
    out: list[str | None] = []
    for proc in procs:
        if proc is None:
            out.append(None)
            continue
        try:
            stdout, _ = proc.communicate(timeout=10)
        except subprocess.SubprocessError:
            proc.kill()
            proc.communicate()
            out.append(None)
            continue
        out.append(stdout.strip() if proc.returncode == 0 else None)
    return out


@functools.lru_cache(maxsize=1)
def _git_info() -> dict | None:
    # only if this very file is tracked: a wheel inside some other repo's .venv is no checkout
    marker = PROJECT_ROOT / "vmsctl" / "__init__.py"
    is_tracked, commit, tracked, untracked = _git_many(
        ("ls-files", "--error-unmatch", "--", str(marker)), ("rev-parse", "HEAD"),
        ("status", "--porcelain", "--untracked-files=no"),
        ("ls-files", "--others", "--exclude-standard"))
    if is_tracked is None or commit is None:
        return None
    return {
        "commit": commit,
        "dirty": None if tracked is None else bool(tracked),
        "untracked": None if untracked is None else len(untracked.splitlines()),
    }


def _version(dist: str, module: str | None = None) -> str | None:
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version(dist)
    except PackageNotFoundError:
        pass
    if module is not None:
        try:
            return getattr(__import__(module), "__version__", None)
        except ImportError:
            return None
    return None


@functools.lru_cache(maxsize=1)
def _versions() -> tuple:
    import mujoco
    import numpy

    return (("vmsctl", _version("vmsctl")), ("mujoco", mujoco.__version__),
            ("numpy", numpy.__version__), ("scipy", _version("scipy", "scipy")),
            ("python", platform.python_version()), ("hydra", _version("hydra-core", "hydra")),
            ("omegaconf", _version("omegaconf", "omegaconf")))


def versions() -> dict:
    """Versions of vmsctl and of what its results depend on (None where not installed); looked
    up once per process."""
    return dict(_versions())


def collect(cfg_container: dict, seed: int | None, wall_time: float | None) -> dict:
    """The provenance record of one run.

    ``cfg_container``: the resolved configuration as plain containers (e.g.
    ``OmegaConf.to_container(cfg, resolve=True)``); ``seed``: the run's seed; ``wall_time``:
    seconds the run took. Every value is JSON-serialisable (non-finite floats as None).
    """
    cfg = _jsonable(cfg_container)
    return {
        "config": cfg,
        "config_sha256": config_hash(cfg),
        "config_hash_excludes": list(HASH_EXCLUDED_KEYS),
        "code_sha256": code_hash(),
        "mjcf_sha256": mjcf_hash(cfg),
        "versions": versions(),
        "git": git_info(),
        "platform": {
            "system": platform.system(),
            "release": platform.release(),
            "machine": platform.machine(),
            "processor": platform.processor() or None,
            "node": platform.node(),
            "python_implementation": platform.python_implementation(),
            "executable": sys.executable,
        },
        "argv": list(sys.argv),
        "seed": seed,
        "wall_time": None if wall_time is None else _jsonable(float(wall_time)),
        "timestamp": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
