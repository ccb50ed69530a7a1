"""Errors a user of qpctrl can catch by name."""

from __future__ import annotations


class QpctrlError(Exception):
    """Base class of every error qpctrl raises on purpose."""


class ModelError(QpctrlError):
    """The robot model could not be loaded or does not have what was asked for."""


class ConfigurationError(QpctrlError):
    """A joint configuration, gain, weight or limit has a wrong shape, unit or range."""
