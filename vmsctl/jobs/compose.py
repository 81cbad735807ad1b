"""From override strings to a checked experiment: the composition layer every entry point shares.

``python -m benchmarks.run`` (through ``@hydra.main``), ``benchmarks.tune.study``,
``benchmarks.doctor`` and the Python front door :func:`vmsctl.run` (through Hydra's Compose
API, :func:`compose`) all turn a composed config into an experiment here, so they accept the
same overrides and reject bad input with the same one line:

- :func:`describe_hydra_error` / :func:`config_error_from_hydra`: what Hydra raised while
  composing (unknown group option, misspelt key, wrong type, unparsable override), as one line
  naming the key, the value and what is accepted;
- :func:`resolve_config`: the composed config resolved to plain containers (a missing gain set,
  an interpolation that does not resolve: ConfigError);
- :func:`validate_container`: the schema (:class:`vmsctl.config.ExperimentConf`) and the law
  registry (:data:`vmsctl.control.laws.LAWS`, after the user's law modules:
  :mod:`vmsctl.jobs.user_laws`);
- :func:`build_experiment`: the :class:`vmsctl.sim.experiment.Experiment`, every check before the
first
  step.

The configs live in ``conf/`` at the project root (:data:`CONF_DIR`); their structured schemas
are stored in Hydra's ConfigStore by :func:`register_schemas` (``config_schema`` and
``<group>/schema_<group>``), which ``benchmarks`` calls on import and :func:`compose` calls
itself. This module never imports ``benchmarks`` (vmsctl is the lower layer).
"""

from __future__ import annotations

import dataclasses
import difflib
import typing

from hydra.errors import (
    ConfigCompositionException,
    MissingConfigException,
    OverrideParseException,
    SearchPathException,
)
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException

from vmsctl.config import (
    CONF_DIR,
    ControllerConf,
    DisturbanceConf,
    ExperimentConf,
    ModelErrorConf,
    PlantConf,
    ScenarioConf,
    SensingConf,
    SimConf,
)
from vmsctl.errors import ConfigError, VmsctlError

__all__ = ["CONF_DIR", "GROUP_SCHEMAS", "COMPOSE_ERRORS", "BuildError", "register_schemas",
           "compose", "describe_hydra_error", "config_error_from_hydra", "resolve_config",
           "validate_container", "build_experiment", "error_message", "one_line",
           "schema_config", "unknown_key_message"]


#: group -> schema dataclass; each group's yaml files start with ``defaults: [schema_<group>]``.
GROUP_SCHEMAS = {
    "controller": ControllerConf,
    "model_error": ModelErrorConf,
    "disturbance": DisturbanceConf,
    "scenario": ScenarioConf,
    "sim": SimConf,
    "plant": PlantConf,
    "sensing": SensingConf,
}

#: what Hydra raises while composing a config (the caller reports it as invalid input)
COMPOSE_ERRORS = (ConfigCompositionException, OverrideParseException, SearchPathException)


class BuildError(Exception):
    """A ValueError/TypeError while building the experiment (invalid input); ``__cause__``."""


# ---------------------------------------------------------------------------- composing
def register_schemas() -> None:
    """Store ``config_schema`` (:class:`ExperimentConf`, the schema of ``config.yaml``) and
    ``<group>/schema_<group>`` (each group's schema) in Hydra's ConfigStore. Idempotent."""
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    cs.store(name="config_schema", node=ExperimentConf, provider="vmsctl")
    for group, node in GROUP_SCHEMAS.items():
        cs.store(group=group, name=f"schema_{group}", node=node, provider="vmsctl")


def compose(overrides: typing.Sequence[str], job_name: str = "vmsctl") -> DictConfig:
    """``conf/config.yaml`` composed with ``overrides`` through Hydra's Compose API
    (``hydra.initialize_config_dir`` + ``hydra.compose``), the way ``python -m benchmarks.run``
    composes it; the user's law modules (``+controller.module=...``, entry points) are loaded
    first so that ``controller=<their law>`` resolves (:func:`vmsctl.jobs.user_laws.prepare`). A
    Hydra instance initialised before (in this process) is cleared, as Hydra requires.
    Raises ConfigError (one line naming the key, :func:`config_error_from_hydra`)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from vmsctl.jobs import user_laws

    overrides = list(overrides)
    register_schemas()
    user_laws.prepare(overrides)
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3",
                                   job_name=job_name):
            return hydra_compose(config_name="config", overrides=overrides)
    except (*COMPOSE_ERRORS, MissingConfigException) as exc:
        raise config_error_from_hydra(exc, overrides) from None


# ---------------------------------------------------------------------------- messages
def one_line(text: str) -> str:
    """``text`` on one line (MuJoCo's and OmegaConf's messages span several)."""
    return "; ".join(part.strip() for part in str(text).splitlines() if part.strip())


def _schema_node(dotted: str, root: type | None = None) -> type | None:
    """The dataclass of ``root`` (default ExperimentConf) at ``dotted`` ('' is the root), or
    None."""
    cls: typing.Any = root or ExperimentConf
    for part in [p for p in dotted.split(".") if p]:
        if not dataclasses.is_dataclass(cls):
            return None
        hints = typing.get_type_hints(cls)
        if part not in hints:
            return None
        cls = hints[part]
    return cls if dataclasses.is_dataclass(cls) else None


def _field_type(dotted: str) -> str | None:
    parent, _, name = dotted.rpartition(".")
    cls = _schema_node(parent)
    if cls is None:
        return None
    t = typing.get_type_hints(cls).get(name)
    if t is None or t is typing.Any:
        return None
    return getattr(t, "__name__", None) or str(t)


def unknown_key_message(key: str, value: object, root: type | None = None,
                        prefix: str = "") -> str:
    """``ConfigError: KEY=VALUE is not a config key: expected a key of PARENT (one of ...);
    did you mean ...?`` for ``key`` of the schema dataclass ``root`` (default ExperimentConf;
    ``prefix``: the dotted place of ``root`` in the command line, e.g. ``tune``)."""
    rel = key.removeprefix(prefix + ".") if prefix else key
    parent, _, name = rel.rpartition(".")
    cls = _schema_node(parent, root)
    parent = ".".join(p for p in (prefix, parent) if p)
    where = parent or "the top level"
    if cls is None:
        keys: list[str] = []
    else:
        keys = [f.name for f in dataclasses.fields(cls)]
    msg = f"ConfigError: {key}={value} is not a config key"
    if keys:
        msg += f": expected a key of {where} (one of {', '.join(keys)})"
        close = difflib.get_close_matches(name, keys, n=1)
        if close:
            msg += f"; did you mean {parent + '.' if parent else ''}{close[0]}?"
    if key == "resume":
        msg += "; the resume switch is added with +resume=false (or VMSCTL_NO_RESUME=1)"
    return msg


def _override_value(key: str, overrides: list[str]) -> str | None:
    for tok in reversed(overrides):
        k, sep, v = tok.partition("=")
        if sep and k.lstrip("+~") == key:
            return v
    return None


def _missing_option(exc: MissingConfigException) -> tuple[str | None, str | None, str]:
    """(group, option, message) of a config-group option Hydra could not find."""
    missing = str(exc.missing_cfg_file)
    group, _, option = missing.rpartition("/")
    options = [o for o in (exc.options or []) if not str(o).startswith("schema_")]
    if group and options:
        text = (f"ConfigError: {group}={option} is invalid: expected one of "
                f"{', '.join(options)} (the options of config group '{group}', "
                f"Hydra: could not find '{missing}')")
        if group == "controller":
            from vmsctl.jobs.user_laws import HOW_TO_REGISTER

            text += f"; {HOW_TO_REGISTER}"
        return group, option, text
    return None, None, f"ConfigError: {one_line(exc)}"


def _unparsable(exc: OverrideParseException, overrides: list[str]) -> tuple[str, str]:
    """(the override that does not parse, message)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    bad = exc.override
    parser = OverridesParser.create()
    for tok in overrides:
        if tok.startswith("-"):
            continue
        try:
            parser.parse_override(tok)
        except Exception:  # noqa: BLE001 - the first one that does not parse
            bad = tok
            break
    reason = one_line(exc.message).split("; See https://")[0]
    return bad, (f"ConfigError: cannot parse the override {bad!r} ({reason}): expected "
                 "key=value in Hydra's override grammar "
                 "(https://hydra.cc/docs/advanced/override_grammar/basic)")


def _hydra_error_fields(exc: BaseException, overrides: list[str]
                        ) -> tuple[str | None, object, str]:
    """(key, value, ``<Type>: <message>``) of an error Hydra raised while composing."""
    cause = exc.__cause__
    if isinstance(exc, MissingConfigException) and exc.missing_cfg_file:
        return _missing_option(exc)
    if isinstance(exc, OverrideParseException):
        bad, text = _unparsable(exc, overrides)
        return "override", bad, text
    if isinstance(cause, OmegaConfBaseException):
        key = str(getattr(cause, "full_key", "") or "")
        value = _override_value(key, overrides) if key else None
        reason = one_line(getattr(cause, "msg", None) or str(cause)).split("; full_key")[0]
        if isinstance(cause, (ConfigKeyError, ConfigAttributeError)) and key:
            return key, value, unknown_key_message(key, value)
        if key:
            want = _field_type(key)
            return key, value, (
                f"ConfigError: {key}={value} is invalid: expected "
                f"{'a value of type ' + want if want else 'a value of the schema type'} "
                f"({reason})")
        return None, None, f"ConfigError: {one_line(exc)} ({reason})"
    return None, None, f"{type(exc).__name__}: {one_line(exc)}"


def describe_hydra_error(exc: BaseException, overrides: list[str]) -> str:
    """One line for an error Hydra raised while composing the config of ``overrides``."""
    return _hydra_error_fields(exc, list(overrides))[2]


def config_error_from_hydra(exc: BaseException, overrides: list[str]) -> ConfigError:
    """The ConfigError of :func:`describe_hydra_error`'s line (``key``: the config key, group
    or ``override``; its message: the line without the ``ConfigError: `` prefix)."""
    key, value, text = _hydra_error_fields(exc, list(overrides))
    message = text.removeprefix("ConfigError: ")
    return ConfigError(key or "config", value, "a config Hydra can compose", message)


def error_message(exc: BaseException) -> str:
    """The one line reported for invalid input: ``<Type>: <message>``."""
    return one_line(f"{type(exc).__name__}: {exc}")


# ---------------------------------------------------------------------------- checks
def schema_config() -> DictConfig:
    """``OmegaConf.structured(ExperimentConf)``: the copy Hydra's ConfigStore hands out of the
    one :func:`register_schemas` stored as ``config_schema`` (~2 ms; converting the dataclass
    again takes ~17 ms), else (the entry is missing or of another type) the conversion."""
    try:
        from hydra.core.config_store import ConfigStore

        node = ConfigStore.instance().load("config_schema.yaml").node
        if isinstance(node, DictConfig) and OmegaConf.get_type(node) is ExperimentConf:
            return node
    except (ImportError, OSError, LookupError, AttributeError):  # another Hydra layout (its
        pass  # ConfigLoadError is an OSError): the conversion below gives the same schema
    return OmegaConf.structured(ExperimentConf)


def validate_container(container: dict) -> DictConfig:
    """Raise ConfigError for what Hydra lets through: keys added with ``+`` that the schema does
    not know, and a law name not registered in :data:`vmsctl.control.laws.LAWS` (after importing the
    modules of ``+controller.module=...`` and the ``vmsctl.laws`` entry points:
    :func:`vmsctl.jobs.user_laws.load_for`, which also takes ``controller.module`` out of the
    copy validated). Returns the container merged onto the schema (a structured config of
    :class:`ExperimentConf`, which :func:`vmsctl.sim.experiment.to_conf` converts without
    merging)."""
    from vmsctl.jobs import user_laws

    container = user_laws.load_for(container)
    _check_tracking(container.get("tracking"))
    try:
        merged = OmegaConf.merge(schema_config(), container)
    except OmegaConfBaseException as exc:
        key = str(getattr(exc, "full_key", None) or "config")
        value = OmegaConf.select(OmegaConf.create(container), key, default=None)
        if isinstance(exc, (ConfigKeyError, ConfigAttributeError)):
            raise ConfigError(key, value, "a key of vmsctl.config.ExperimentConf",
                              unknown_key_message(key, value).split(": ", 1)[1]) from None
        reason = one_line(exc.msg or str(exc)).split("; full_key")[0]
        raise ConfigError(key, value, f"a value of the schema vmsctl.config.ExperimentConf "
                          f"({reason})") from None
    from vmsctl.control.laws import LAWS

    name = container.get("controller", {}).get("name")
    if name not in LAWS:
        raise ConfigError("controller.name", name, f"one of {sorted(LAWS)} "
                          f"(vmsctl.control.laws.LAWS; {user_laws.HOW_TO_REGISTER})")
    return merged


#: the tracking backends (``+tracking=<backend>``: conf/tracking/)
TRACKING_BACKENDS = ("mlflow",)


def _check_tracking(tracking: object) -> None:
    """ConfigError for a tracking backend that does not exist, or tracking settings given
    without ``+tracking=mlflow`` (they would do nothing)."""
    if not isinstance(tracking, dict):
        return
    backend = tracking.get("backend")
    if backend is not None and backend not in TRACKING_BACKENDS:
        raise ConfigError("tracking.backend", backend, f"null or one of {TRACKING_BACKENDS} "
                          "(set by +tracking=mlflow)")
    for key in ("uri", "experiment"):
        if backend is None and tracking.get(key) is not None:
            raise ConfigError(f"tracking.{key}", tracking[key], "a tracking backend to go with "
                              "it: add +tracking=mlflow (docs/tracking.md)")


def _resolves_to_none(sets: DictConfig, name: str) -> bool:
    """Whether ``controller.gain_sets.<name>`` is null once resolved (unresolvable counts as
    not null: the resolution below reports it)."""
    try:
        return OmegaConf.select(sets, name, default=None) is None
    except OmegaConfBaseException:
        return False


def _check_gain_set(cfg: DictConfig) -> None:
    """ConfigError where ``controller.gain_set`` names no set of ``controller.gain_sets`` or
    one that is null on this plant (``tuned`` points at ``plant.tuned_gain_set``)."""
    gain_set = OmegaConf.select(cfg, "controller.gain_set", default=None)
    sets = OmegaConf.select(cfg, "controller.gain_sets", default=None)
    if isinstance(sets, DictConfig) and len(sets) and gain_set not in sets:
        raise ConfigError("controller.gain_set", gain_set,
                          f"one of the gain sets {sorted(sets)} (controller.gain_sets)")
    if isinstance(sets, DictConfig) and gain_set in sets and _resolves_to_none(sets, gain_set):
        have = [k for k in sorted(sets) if not _resolves_to_none(sets, k)]
        plant = OmegaConf.select(cfg, "plant.name", default=None)
        tuned = OmegaConf.select(cfg, "plant.tuned_gain_set", default=None)
        why = (f"no {tuned!r} set in its conf/controller file" if tuned is not None else
               "plant.tuned_gain_set is null: no tuned sets for this plant")
        raise ConfigError("controller.gain_set", gain_set,
                          f"a gain set this law has on plant {plant!r}: one of {have} ({why}; "
                          "benchmarks.tune makes one)")


def resolve_config(cfg: DictConfig) -> dict:
    """The resolved config as plain containers; ConfigError where it does not resolve."""
    _check_gain_set(cfg)
    try:
        return OmegaConf.to_container(cfg, resolve=True)
    except OmegaConfBaseException as exc:
        key = str(getattr(exc, "full_key", None) or "config")
        value = OmegaConf.select(cfg, key, default=None, throw_on_resolution_failure=False)
        reason = one_line(getattr(exc, "msg", None) or exc)
        raise ConfigError(key, value, f"a value that resolves ({reason})") from None


def build_experiment(container: dict):
    """Validate ``container`` (a resolved config, ``resume`` popped) and build its
    :class:`vmsctl.sim.experiment.Experiment`: every check before the first step. Raises a
    VmsctlError on invalid input, or :class:`BuildError` (cause: the ValueError/TypeError that
    building raised)."""
    from vmsctl.sim.experiment import Experiment

    merged = validate_container(container)
    try:
        return Experiment(merged)
    except VmsctlError:
        raise
    except (ValueError, TypeError) as exc:
        raise BuildError(exc) from exc
