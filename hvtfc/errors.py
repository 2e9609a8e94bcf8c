"""Exception types shared by the whole package.

Every error a user can cause (bad input, a value outside a model's domain, a
broken config, a missing artifact) derives from :class:`HvtfcError`; the
command line turns those into one line on stderr and exit code 2.
"""

from __future__ import annotations


class HvtfcError(Exception):
    """Base class of all user-facing errors."""


class InputError(HvtfcError, ValueError):
    """An argument has the wrong shape, type or a non-finite value."""


class DomainError(HvtfcError, ValueError):
    """A value lies outside the domain where a model is defined."""


class ConfigError(HvtfcError, ValueError):
    """A config file is missing, malformed or holds an invalid value."""


class ArtifactError(HvtfcError):
    """An artifact is missing, corrupt, foreign or stale."""
