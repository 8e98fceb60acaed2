"""Errors of the bag writer and reader, all under :class:`BagError` (a :class:`UvmsError`)."""

from __future__ import annotations

from uvms_core.errors import UvmsError


class BagError(UvmsError):
    """Base of every error this package raises."""


class BagConfigurationError(BagError):
    """A writer option is invalid (chunk size, compression)."""


class BagOutputError(BagError):
    """The bag folder cannot be created or written."""


class UnknownMessageTypeError(BagError):
    """A message type name is malformed or its .msg definition is not installed."""


class BagFormatError(BagError):
    """A path is not a bag folder or MCAP file this package can read."""


class CdrLayoutError(BagError):
    """A definition the CDR layout cannot walk, or message bytes shorter than their definition needs."""
