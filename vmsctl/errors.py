"""Typed exceptions of vmsctl.

Every message names the offending key or part, the value found and what is accepted, so a
user can fix the input without reading code (docs/design.md, "Conventions").
"""

from __future__ import annotations

__all__ = ["VmsctlError", "PlantError", "ConfigError", "TaskStackError", "DivergenceError"]


class VmsctlError(Exception):
    """Base class of every error vmsctl raises on purpose."""


class PlantError(VmsctlError, ValueError):
    """The MJCF plant lacks a part vmsctl needs (free joint, site, actuators) or cannot load."""


class ConfigError(VmsctlError, ValueError):
    """A configuration value is out of its accepted range; the message names key and range."""

    def __init__(self, key: str, value: object, accepted: str, message: str | None = None):
        self.key, self.value, self.accepted = key, value, accepted
        super().__init__(message or f"{key}={value!r} is invalid: expected {accepted}")


class TaskStackError(VmsctlError, ValueError):
    """The task stack violates an assumption of the paper (e.g. Assumption 4, m >= d)."""


class DivergenceError(VmsctlError, RuntimeError):
    """The closed loop left the physically meaningful region (NaN/Inf, MuJoCo warning)."""
