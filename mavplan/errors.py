"""Errors a user can act on.

Every error that reaches the CLI is one of these: a single line that names the problem and, where
there is one, the fix. The CLI prints it as ``mavplan: error: <message>`` and exits with status 2.
"""

from __future__ import annotations


class MavplanError(Exception):
    """Base class: bad input or a request mavplan cannot honour."""


class InputError(MavplanError):
    """An input file or option is unreadable, malformed or out of range."""


class PlanningError(MavplanError):
    """The inputs are valid but no mission can be planned from them (e.g. nothing left to fly)."""
