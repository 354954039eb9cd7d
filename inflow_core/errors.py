"""The project's exception hierarchy (STYLE 7): every user-facing error is an InflowError."""

from __future__ import annotations

__all__ = ["InflowError", "InflowConfigError", "InflowDimensionError"]


class InflowError(Exception):
    """Root of every error raised on purpose by rotor-inflow."""


class InflowConfigError(InflowError, ValueError):
    """A value given by the user is outside what is allowed; the message names the value and the allowed range."""


class InflowDimensionError(InflowError, ValueError):
    """An array has the wrong shape; the message names the array, the expected and the actual shape."""
