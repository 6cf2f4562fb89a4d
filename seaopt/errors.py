"""Exception types raised for user errors."""

from __future__ import annotations

__all__ = ["SeaoptError", "ValidationError", "ProblemFileError"]


class SeaoptError(Exception):
    """Base class of every error seaopt raises on purpose."""


class ValidationError(SeaoptError, ValueError):
    """A parameter is outside its allowed range; the message names the field."""


class ProblemFileError(SeaoptError, ValueError):
    """A problem file cannot be read or holds an unknown or malformed entry."""
