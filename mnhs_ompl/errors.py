"""Typed errors of the package.

Every error a user can cause by bad input is a ``MnhsError``; the CLI prints its message on one line and
exits non-zero. Search failures are typed too (``NoPathError``, ``SearchStopped``) so callers never test for ``None``.
"""
from __future__ import annotations

import reprlib
from pathlib import Path
from typing import Any

_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxtuple, _SHORT.maxdict = 3, 8, 8, 6
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 80, 80, 40


class MnhsError(Exception):
    """Base class of all errors the package raises on purpose."""


class FileFieldError(MnhsError, ValueError):
    """A file is invalid: the message names the file, the field (a dotted path) and the value."""

    default_file = "<input>"

    def __init__(self, file: str | Path | None, field: str | None, value: Any, problem: str):
        self.file = str(file) if file is not None else self.default_file
        self.field = field
        self.value = value
        self.problem = problem
        where = self.file if field is None else f"{self.file}: field '{field}'"
        shown = _SHORT.repr(value)  # bounded: a nested or alias-expanded YAML value is never printed whole
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{where}: {problem} (value: {shown})")


class WorldError(FileFieldError):
    """A world file (or world definition) is invalid: names the file, the field and the value."""

    default_file = "<world>"


class CampaignError(FileFieldError):
    """A benchmark campaign file (or the campaign built from the command line) is invalid: names the file,
    the field (a path such as ``planners[2].settings``) and the value, like ``WorldError``."""

    default_file = "<campaign>"


class NoPathError(MnhsError):
    """The search proved that no path exists between start and goal at the unit resolution."""


class SearchStopped(MnhsError):
    """The search's stop condition (time limit, OMPL termination condition) fired before any path."""


class InvalidEndpointError(MnhsError, ValueError):
    """Start or goal is outside the workspace or in collision."""

    def __init__(self, which: str, problem: str):
        self.which = which
        super().__init__(f"{which} {problem}")
