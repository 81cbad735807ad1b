"""The user's own laws at every entry point: a module named on the command line, or an installed
package's entry points.

A law is a subclass of :class:`vmsctl.control.laws.HierarchicalLaw` registered with
:func:`vmsctl.control.laws.register_law` (examples/my_controller.py). Two ways bring it to
``benchmarks.run``, ``benchmarks.tune.study``, ``benchmarks.doctor`` and :func:`vmsctl.run` without
a
script of one's own:

- ``+controller.module=my_pkg.my_laws``: the module is imported (from ``sys.path``: the working
  directory under ``python -m``, or an installed package) before the config is composed and again
  in every job (a launcher's worker process too), so its ``register_law`` calls run there;
- an installed package declaring the entry point group ``vmsctl.laws``
(``[project.entry-points.
  "vmsctl.control.laws"]`` in its pyproject.toml): ``my_law = "my_pkg.my_laws:MyLaw"`` (a law class,
  registered under the entry point's name) or ``my_pkg = "my_pkg.my_laws"`` (a module that
  registers its laws on import). The group is read through :func:`importlib.metadata.
  entry_points` only when a law name is not known yet, so a run of the built-in laws pays
  nothing.

``controller=<law>`` (the config-group form) works for a registered law without a yaml file of
its own: :func:`prepare` stores ``controller/<law>`` in Hydra's ConfigStore as the law's
``config_base`` option (class attribute, default ``csma``: CSMA's gain sets, Section 6) with
``name: <law>``. ``controller.name=<law>`` keeps the selected group's gains, as before.
``controller.module`` itself is left out of the validated experiment config (it names code, not
a setting) but stays in the recorded config and its hash.
"""

from __future__ import annotations

import importlib
import sys
import typing

from vmsctl.errors import ConfigError

__all__ = ["ENTRY_POINT_GROUP", "HOW_TO_REGISTER", "MODULE_KEY", "import_law_modules",
           "load_entry_points", "load_for", "prepare", "law_modules", "entry_point_errors"]

#: the entry point group an installed package declares its laws in
ENTRY_POINT_GROUP = "vmsctl.laws"
#: the override naming the user's law module(s)
MODULE_KEY = "controller.module"
#: the hint every unknown-law error ends with
HOW_TO_REGISTER = ("a law of your own: subclass vmsctl.HierarchicalLaw, register it with "
                   "vmsctl.register_law in a module and add +controller.module=MODULE, or "
                   f"declare it in an installed package's entry point group '{ENTRY_POINT_GROUP}'"
                   " (docs/python-api.md)")

_entry_point_errors: list[str] = []


def entry_point_errors() -> list[str]:
    """One line per entry point of :data:`ENTRY_POINT_GROUP` that failed to load."""
    return list(_entry_point_errors)


def law_modules(value: object) -> list[str]:
    """The module names of a ``controller.module`` value (a name, a list of names, or null)."""
    if value is None or value == "":
        return []
    if isinstance(value, str):
        return [value]
    if isinstance(value, list | tuple) and all(isinstance(v, str) and v for v in value):
        return list(value)
    raise ConfigError(MODULE_KEY, value, "an importable module name (or a list of them) that "
                      "registers laws with vmsctl.register_law")


def import_law_modules(value: object) -> list[str]:
    """Import the module(s) of a ``controller.module`` value; ConfigError naming the key where
    one cannot be imported. Returns the names."""
    names = law_modules(value)
    for name in names:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise ConfigError(MODULE_KEY, name, "an importable module that registers laws "
                              f"(ImportError: {exc}; it must be on sys.path: the working "
                              "directory, PYTHONPATH or an installed package)") from None
    return names


def _register_entry_point(ep) -> None:
    from vmsctl.control.laws import LAWS, HierarchicalLaw, register_law

    obj = ep.load()
    if isinstance(obj, type) and issubclass(obj, HierarchicalLaw):
        if LAWS.get(ep.name) is not obj:
            register_law(obj, ep.name)


def load_entry_points() -> None:
    """Load every entry point of :data:`ENTRY_POINT_GROUP` (called where a law name is not
    known: a package installed since the last look is found). One that fails to load is
    reported on stderr (once) and in :func:`entry_point_errors`, never silently dropped; the
    others still load."""
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            _register_entry_point(ep)
        except Exception as exc:  # noqa: BLE001 - a broken package must not stop the others
            line = f"entry point {ep.name} = {ep.value} ({ENTRY_POINT_GROUP}): " \
                   f"{type(exc).__name__}: {exc}"
            if line not in _entry_point_errors:
                _entry_point_errors.append(line)
                print(f"vmsctl: warning: could not load {line}", file=sys.stderr, flush=True)


def _ensure_known(names: typing.Iterable[str]) -> None:
    """Load the entry points where one of ``names`` is not a registered law yet."""
    from vmsctl.control.laws import LAWS

    if any(n not in LAWS for n in names if isinstance(n, str)):
        load_entry_points()


def load_for(container: dict) -> dict:
    """Bring the laws of a resolved config into the registry: import its ``controller.module``
    and, where ``controller.name`` is still unknown, the entry points. Returns ``container``
    without ``controller.module`` (a shallow copy; the argument is left as it is)."""
    ctrl = container.get("controller")
    if not isinstance(ctrl, dict):
        return container
    if "module" in ctrl:
        import_law_modules(ctrl["module"])
        ctrl = {k: v for k, v in ctrl.items() if k != "module"}
        container = {**container, "controller": ctrl}
    _ensure_known([ctrl.get("name")])
    return container


def _override_values(overrides: typing.Sequence[str], key: str) -> list[str]:
    """The values given to ``key`` (with or without ``+``/``++``) in ``overrides``, a sweep's
    comma-separated choices split."""
    out: list[str] = []
    for tok in overrides:
        k, sep, v = tok.partition("=")
        if sep and k.lstrip("+") == key:
            out.extend(p.strip() for p in v.split(",") if p.strip())
    return out


def _yaml_options() -> set[str]:
    """The options of the controller config group that are yaml files in ``conf/controller``."""
    from vmsctl.config import CONF_DIR

    return {p.stem for p in (CONF_DIR / "controller").glob("*.yaml")}


def _store_law_configs() -> None:
    """``controller/<law>`` in Hydra's ConfigStore for each registered law without a yaml file
    in ``conf/controller``: its ``config_base`` option (default csma) with ``name: <law>``."""
    from hydra.core.config_store import ConfigStore

    from vmsctl.control.laws import LAWS

    have = _yaml_options()
    cs = ConfigStore.instance()
    for name, cls in LAWS.items():
        if name in have:
            continue
        base = getattr(cls, "config_base", "csma")
        cs.store(group="controller", name=name, provider="vmsctl.jobs.user_laws",
                 node={"defaults": [base, "_self_"], "name": name})


def prepare(overrides: typing.Sequence[str]) -> None:
    """Before composing ``overrides``: import the modules they name with
    ``controller.module=...``, load the entry points where ``controller=`` or
    ``controller.name=`` names a law not known yet, and store a ``controller/<law>`` config for
    each registered law without a yaml file (:func:`_store_law_configs`)."""
    modules = _override_values(overrides, MODULE_KEY)
    wanted = _override_values(overrides, "controller") + _override_values(
        overrides, "controller.name")
    if not modules and all(w in _yaml_options() for w in wanted):
        return  # only the shipped laws: nothing to import (the CLI's start-up stays as it was)
    for name in modules:
        import_law_modules(name.strip("'\""))
    _ensure_known(wanted)
    _store_law_configs()
