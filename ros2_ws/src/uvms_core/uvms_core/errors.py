"""The suite's root exception: every error it raises on purpose is a :class:`UvmsError`.

Each typed error keeps the built-in base it had (``ValueError`` for bad input,
``KeyError`` for an unknown name, ...) and adds :class:`UvmsError`, so that a
caller can catch everything the suite reports with one clause
(``except UvmsError``) and still tell the kinds apart.
"""

from __future__ import annotations


class UvmsError(Exception):
    """Root of every error the UVMS suite raises on purpose (the message says what and why)."""
