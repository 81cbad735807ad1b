"""Provenance of a result file: what produced it, from which code, on which machine.

Every ``metrics.json`` the harness writes carries ``provenance = collect(...)`` (docs/design.md,
"Conventions"): the resolved configuration and its hash, the package version and git commit,
the MuJoCo / numpy / Python / Hydra versions, the platform, the seed, the wall time and a
timestamp. Two runs with the same ``config_sha256``, ``git.commit`` (not dirty) and versions
are the same experiment.

The hash covers the experiment only: the top-level keys in :data:`HASH_EXCLUDED_KEYS`
(``hydra``: Hydra's runtime settings, ``quiet``: console output, ``resume``: the harness's
resume switch, ``results``: where the job's row goes, :mod:`vmsctl.jobs.results_db`,
``tracking``: where a job is logged, :mod:`benchmarks.sweep.tracking`) are left out, so
``quiet=true`` or another output dir gives the same hash; the recorded ``config`` keeps them.
``benchmarks.run`` uses the hash to resume a sweep.

The code is identified by :func:`code_hash` (``code_sha256``: the sources a job runs, the
files of :data:`CODE_FILES` under the project root, by relative path and content) and
:func:`mjcf_hash` (``mjcf_sha256``: the plant's MJCF file and every file it loads: its
``<include>`` files, meshes, textures, height fields, skins; :func:`mjcf_files`). Unlike the
git commit they also see uncommitted edits, and they ignore edits elsewhere (docs, tests).
``conf/`` is not hashed: a job reads its configuration only through the resolved config, which
:func:`config_hash` covers value by value, so hashing the files would only re-run results after
edits that change nothing a job reads (a comment, a new option file). Resume re-uses a result
only where both hashes and :func:`versions` (the libraries results depend on) equal the running
code's.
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
           "git_info", "versions", "HASH_EXCLUDED_KEYS", "CODE_FILES", "code_hash", "mjcf_hash",
           "mjcf_files", "versions_difference"]

#: top-level keys that do not change the experiment and are left out of :func:`config_hash`
HASH_EXCLUDED_KEYS = ("hydra", "quiet", "resume", "results", "tracking")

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
#: package, the whole harness (a job, a study or a sweep's aggregation runs any of its modules)
#: and the Hydra launcher plugin (configs are covered by the config hash, module docstring)
CODE_FILES = ("vmsctl/**/*.py", "benchmarks/**/*.py", "hydra_plugins/**/*.py")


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


def _mjcf_path(cfg_container: dict) -> Path | None:
    """The plant's MJCF file (``plant.mjcf``, resolved as :func:`vmsctl.sim.experiment.resolve_mjcf`
    does), or None where the config names none."""
    path = (cfg_container.get("plant") or {}).get("mjcf") if isinstance(cfg_container, dict) \
        else None
    if not isinstance(path, str):
        return None
    p = Path(path).expanduser()
    if not p.is_file() and not p.is_absolute():
        p = PROJECT_ROOT / path
        if not p.is_file():  # an installed package's shipped model (vmsctl.config.MJCF_DIR)
            from vmsctl.config import shipped_mjcf

            p = shipped_mjcf(path) or p
    return p


#: asset elements whose file attributes MuJoCo loads, and the compiler directory each is
#: relative to (MuJoCo's XML reference, ``compiler``: meshdir for meshes, height fields and
#: skins, texturedir for textures, assetdir for both where those are unset)
_ASSET_DIRS = {"mesh": "meshdir", "hfield": "meshdir", "skin": "meshdir", "texture": "texturedir"}
_FILE_ATTRS = ("file", "fileright", "fileleft", "fileup", "filedown", "filefront", "fileback")


def _first_file(*candidates: Path) -> Path:
    """The first of ``candidates`` that is a file, else the first (a missing file)."""
    return next((c for c in candidates if c.is_file()), candidates[0])


def mjcf_files(model: str | Path) -> list[tuple[Path, bool]]:
    """``(path, exists)`` of the MJCF file ``model`` and of every file it loads, in the order
    met: ``<include file>`` (recursively) and the files of meshes, height fields, skins and
    textures. Paths are resolved as MuJoCo 4.2 resolves them (checked on it: an include or asset
    relative to the main model's directory, asset files below the compiler's meshdir /
    texturedir / assetdir there, falling back to the directory of the file naming it), absolute
    paths as they are. An unreadable or malformed file is listed and not followed."""
    import xml.etree.ElementTree as ET

    main = Path(model)
    base = main.parent
    seen: dict[Path, bool] = {}
    dirs: dict[str, str] = {}
    assets: list[tuple[str, str, Path]] = []

    def visit(f: Path) -> None:
        if f in seen:
            return
        seen[f] = f.is_file()
        try:
            root = ET.parse(f).getroot()
        except (OSError, ET.ParseError):
            return
        for el in root.iter():
            if el.tag == "include" and el.get("file"):
                name = Path(el.get("file"))
                visit(name if name.is_absolute() else _first_file(base / name, f.parent / name))
            elif el.tag == "compiler":
                dirs.update({k: el.get(k) for k in ("meshdir", "texturedir", "assetdir")
                             if el.get(k) is not None})
            elif el.tag in _ASSET_DIRS:
                assets.extend((el.tag, el.get(a), f.parent) for a in _FILE_ATTRS if el.get(a))

    visit(main)
    for tag, name, where in assets:
        p = Path(name)
        if not p.is_absolute():
            sub = dirs.get(_ASSET_DIRS[tag], dirs.get("assetdir", ""))
            p = _first_file(base / sub / p, where / p)
        seen.setdefault(p, p.is_file())
    return list(seen.items())


def mjcf_hash(cfg_container: dict) -> str | None:
    """sha256 (hex) of the plant's MJCF file and the files it loads (:func:`mjcf_files`), or None
    where the config names no readable model file. A model that loads no other file hashes as
    its bytes alone (the hash older results recorded); otherwise each file's path (relative to
    the model's directory where below it) and content, a missing one marked as missing."""
    p = _mjcf_path(cfg_container)
    if p is None:
        return None
    try:
        data = p.read_bytes()
    except OSError:
        return None
    files = mjcf_files(p)
    if len(files) == 1:
        return hashlib.sha256(data).hexdigest()
    h = hashlib.sha256()
    for f, exists in files:
        try:
            rel = f.relative_to(p.parent).as_posix()
        except ValueError:
            rel = f.as_posix()
        content = f.read_bytes() if exists else b""
        h.update(b"%d:%s%s%d:" % (len(rel.encode()), rel.encode(), b"+" if exists else b"-",
                                  len(content)))
        h.update(content)
    return h.hexdigest()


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
            ("omegaconf", _version("omegaconf", "omegaconf")),
            ("numba", _version("numba", "numba")), ("llvmlite", _version("llvmlite", "llvmlite")))


def versions() -> dict:
    """Versions of vmsctl and of what its results depend on (None where not installed): MuJoCo,
    numpy, scipy, Python, Hydra, OmegaConf, numba and llvmlite (the compiled kernels); looked
    up once per process."""
    return dict(_versions())


def versions_difference(old: dict | None, new: dict) -> str:
    """The libraries whose versions differ between two :func:`versions` records, as
    ``"mujoco 4.1.0 != 4.2.0, numba None != 0.61.2"`` ("" where none differs; a library the
    older record lacks shows as None)."""
    old = old if isinstance(old, dict) else {}
    return ", ".join(f"{k} {old.get(k)} != {new.get(k)}" for k in sorted({*old, *new})
                     if old.get(k) != new.get(k))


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
