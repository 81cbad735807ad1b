"""What ``python -m benchmarks.run`` changes in Hydra's and Python's start and end, for speed
only (issue 17): every piece is a context manager or a function :func:`benchmarks.run.cli` and
its ``__main__`` use, restores what it patched, and falls back to Hydra's own way where Hydra's
layout differs.

- :func:`compose_once`: ``Hydra.get_mode`` answered without composing the whole config, where
  nothing can set ``hydra.mode`` (:func:`config_may_set_mode`);
- :func:`sweep_configs_composed_once`: in a multirun, the sweeper's check composition of each
  job handed to the basic launcher once instead of composing it again;
- :func:`config_store_shared`: each composition's config repository shares Hydra's
  ConfigStore instead of deep-copying every stored schema;
- :func:`config_files_parsed_once`: a config file read by one composition is not parsed again
  by the next in the same process (a sweep's jobs), unless it changed;
- :func:`exit_now`: the process ends without the interpreter's teardown.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading

__all__ = ["compose_once", "config_files_parsed_once", "config_may_set_mode",
           "config_store_shared", "exit_now", "sweep_configs_composed_once"]

#: what in the command line may set ``hydra.mode`` or bring configs from outside ``conf/``
_MODE_SOURCES = ("hydra.mode", "hydra.searchpath", "--config-dir", "-cd", "--config-path",
                 "-cp")


def config_may_set_mode(argv: list[str]) -> bool:
    """Whether ``hydra.mode`` can come from anywhere but Hydra's own run/multirun flag: an
    override or another config dir in ``argv``, or a config file of ``conf/`` with a ``mode:``
    key (none today; any such key counts, to be safe)."""
    if any(a.lstrip("+~").startswith(_MODE_SOURCES) for a in argv):
        return True
    import benchmarks

    for f in benchmarks.CONF_DIR.rglob("*.yaml"):
        try:
            text = f.read_text()
        except OSError:
            return True
        if "mode:" in text and any(line.split("#", 1)[0].strip().startswith("mode:")
                                   for line in text.splitlines()):
            return True
    return False


@contextlib.contextmanager
def compose_once(argv: list[str]):
    """Hydra composes the whole config twice per command: once (``Hydra.get_mode``) only to
    read ``hydra.mode``, then for the run. Nothing of vmsctl sets ``hydra.mode``, so where
    :func:`config_may_set_mode` says nothing else can, ``get_mode`` answers None without
    composing, which is the answer it would give (the run or multirun flag then decides, as
    before). One composition saved (~0.2 s quiet)."""
    try:
        from hydra._internal.hydra import Hydra
    except ImportError:  # pragma: no cover - another Hydra layout: compose twice
        yield
        return
    with sweep_configs_composed_once(), config_store_shared(), config_files_parsed_once():
        if config_may_set_mode(argv) or not hasattr(Hydra, "get_mode"):
            yield
            return
        original = Hydra.get_mode
        Hydra.get_mode = lambda self, config_name, overrides: None
        try:
            yield
        finally:
            Hydra.get_mode = original


#: at most this many jobs' configs are kept between Hydra's check of a batch and their launch
_SWEEP_CONFIG_CACHE = 256


@contextlib.contextmanager
def sweep_configs_composed_once():
    """In a multirun Hydra composes every job's config twice in this process: the sweeper
    composes each job of a batch to check it (``Sweeper.validate_batch_is_legal``, which
    drops the result), then the basic launcher composes it again to run it. Here each
    composition made for the check is kept and handed, once and unchanged, to the next
    launcher call with the same loader, master config and overrides; every other call composes
    as before. The check still runs first, so a bad override still stops the sweep before any
    job runs. One composition per job saved."""
    try:
        from hydra._internal.config_loader_impl import ConfigLoaderImpl
        from hydra.plugins.sweeper import Sweeper
    except ImportError:  # pragma: no cover - another Hydra layout
        yield
        return
    load, check = ConfigLoaderImpl.load_sweep_config, Sweeper.validate_batch_is_legal
    kept: dict[tuple, list] = {}
    state = {"checking": False, "n": 0}

    def key(loader, master, overrides) -> tuple:
        return (id(loader), id(master), tuple(overrides),
                tuple(master.hydra.overrides.hydra), master.hydra.job.config_name)

    def validate_batch_is_legal(self, batch):
        state["checking"] = True
        try:
            return check(self, batch)
        finally:
            state["checking"] = False

    def load_sweep_config(self, master_config, sweep_overrides):
        k = key(self, master_config, sweep_overrides)
        if state["checking"]:
            cfg = load(self, master_config, sweep_overrides)
            if state["n"] < _SWEEP_CONFIG_CACHE:
                kept.setdefault(k, []).append((master_config, cfg))
                state["n"] += 1
            return cfg
        for i, (master, cfg) in enumerate(kept.get(k, ())):
            if master is master_config:
                del kept[k][i]
                state["n"] -= 1
                return cfg
        return load(self, master_config, sweep_overrides)

    ConfigLoaderImpl.load_sweep_config = load_sweep_config
    Sweeper.validate_batch_is_legal = validate_batch_is_legal
    try:
        yield
    finally:
        ConfigLoaderImpl.load_sweep_config = load
        Sweeper.validate_batch_is_legal = check


@contextlib.contextmanager
def config_store_shared():
    """Every composition (``ConfigLoaderImpl._load_configuration_impl``: once per run, once
    per job of a sweep) wraps Hydra's config repository in a ``CachingConfigRepository``,
    which deep-copies it "to avoid mutating it with initialize_sources()", and with it the
    ConfigStore singleton its structured-config source holds: a copy of every stored schema
    and Hydra config (~12-17 ms). That source only reads the store (``load``, which hands out
    a deep copy of the node it loads, ``get_type``, ``list``), and ``initialize_sources``
    replaces sources without touching it, so here the copy shares the singleton (a deep copy
    of ConfigStore is the instance itself); restored after. Nothing where ConfigStore defines
    its own copy."""
    try:
        from hydra.core.config_store import ConfigStore
    except ImportError:  # pragma: no cover - another Hydra layout
        yield
        return
    if "__deepcopy__" in vars(ConfigStore):
        yield
        return
    ConfigStore.__deepcopy__ = _same_store
    try:
        yield
    finally:
        del ConfigStore.__deepcopy__


def _same_store(self, memo):
    return self


@contextlib.contextmanager
def config_files_parsed_once():
    """Each composition reads every config file of its defaults list afresh (Hydra's
    ``CachingConfigRepository`` caches within one composition only): YAML parsed in pure
    Python, about 40 % of a composition's CPU time (measured 155-175 -> 90-110 ms per
    composition of a Table 2 job). Here the config sources' ``load_config`` keeps what it
    loaded the second time a file is asked for (the first load is handed out as it is: a
    single run pays nothing) and from then on hands out a deep copy of it (so no composition
    can change another's; ~10 ms for a job's 14 files); a file is read again when its
    ``os.stat`` (mtime, size, inode) differs, a packaged config (a ``pkg://`` source) is kept
    for the process. A failed load is not kept (it raises as before). Restored after;
    nothing where Hydra's layout differs."""
    try:
        from hydra._internal.core_plugins.file_config_source import FileConfigSource
        from hydra._internal.core_plugins.importlib_resources_config_source import (
            ImportlibResourcesConfigSource,
        )
    except ImportError:  # pragma: no cover - another Hydra layout
        yield
        return
    import copy

    kept: dict[tuple, tuple] = {}
    seen: set[tuple] = set()
    originals = {}

    def file_identity(source, config_path: str):
        path = os.path.join(source.path, source._normalize_file_name(config_path))
        st = os.stat(os.path.realpath(path))
        return st.st_mtime_ns, st.st_size, st.st_ino

    def cached(cls, identity):
        load = originals[cls] = cls.load_config

        def load_config(self, config_path):
            try:
                ident = identity(self, config_path)
            except OSError:  # not there: Hydra's own error
                return load(self, config_path)
            key = (cls, self.path, self.provider, config_path)
            hit = kept.get(key)
            if hit is None or hit[0] != ident:
                if key not in seen:  # asked for once so far: nothing kept, nothing copied
                    seen.add(key)
                    return load(self, config_path)
                hit = kept[key] = (ident, load(self, config_path))
            return copy.deepcopy(hit[1])

        cls.load_config = load_config

    cached(FileConfigSource, file_identity)
    cached(ImportlibResourcesConfigSource, lambda source, config_path: None)
    try:
        yield
    finally:
        for cls, load in originals.items():
            cls.load_config = load


def exit_now(code: int | None) -> None:
    """End the process of ``python -m benchmarks.run`` with ``code`` without the interpreter's
    teardown: every result is on disk (written atomically and fsynced) and the atexit
    handlers (logging's flush, finalizers) have run, but tearing down the modules and freeing
    numba's and LLVM's objects one by one takes ~0.4-1 s, a third of a short job. Only where no
    other thread runs (a launcher's pool, a user's thread: then Python's own exit joins them)
    and ``code`` is an exit status; otherwise this returns and Python exits as usual."""
    if not (code is None or isinstance(code, int)) or threading.active_count() > 1:
        return
    import atexit

    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code or 0)
