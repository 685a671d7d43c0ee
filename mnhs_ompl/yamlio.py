"""Reading YAML input files (worlds, ROS maps, benchmark campaigns) with errors that name the file, the
field and the value.

One reader for every input format, parametrised by its error class (``WorldError``, ``CampaignError``):
``read_yaml`` parses a file (a malformed one names the line and its text), ``FieldReader`` checks the
parsed mapping field by field (a mistake names the dotted field path such as ``obstacles[3].size``).
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import yaml

from mnhs_ompl.errors import FileFieldError
from mnhs_ompl.filenames import special_file

def _as_float(x: Any) -> float:
    """``float(x)`` of an int or float; a YAML integer too large for a float becomes ``inf``."""
    try:
        return float(x)
    except OverflowError:
        return math.inf if x > 0 else -math.inf


#: libyaml's parser when PyYAML has it: ~40x faster than the pure-Python one (a world of 10^4 polygon
#: points took 8 s to parse), and it refuses more than 1000 nesting levels with a marked error
_C_PARSER = bool(getattr(yaml, "__with_libyaml__", False))
#: the largest YAML input file read (a world, a ROS map's YAML, a campaign): dense maps are images
MAX_YAML_BYTES = 16 << 20


class _Loader(yaml.CSafeLoader if _C_PARSER else yaml.SafeLoader):  # type: ignore[misc]
    """PyYAML's safe loader that also reads YAML 1.2 floats such as ``1e-9`` and ``5E3`` as numbers.

    PyYAML follows YAML 1.1, where an exponent without a dot (``1e-9``) is a *string*; an engineer writing
    ``resolution: 1e-3`` means a number, and would otherwise get "expected a number".
    """


_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+
                    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?)$""", re.X),
    list("-+0123456789."))


#: ``default=REQUIRED`` (the default of every ``FieldReader`` accessor): the field must be present
REQUIRED: Any = ...


def read_yaml(path: Path, error: type[FileFieldError]) -> tuple[str, Any]:
    """(text, parsed data) of a YAML file; unreadable, non-UTF-8 or malformed files raise ``error``."""
    special = special_file(path)
    if special:
        raise error(path, None, str(path), special)
    try:
        size = path.stat().st_size
    except (OSError, ValueError):
        size = 0  # read_text says why
    if size > MAX_YAML_BYTES:
        raise error(path, None, f"{size:,} bytes", f"a YAML file larger than {MAX_YAML_BYTES >> 20} MB is not "
                    "supported (a dense map is an occupancy image or a ROS map)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise error(path, None, str(path), f"not a UTF-8 text file ({e.reason} at byte {e.start})") from None
    except OSError as e:
        raise error(path, None, str(path), f"cannot read file: {e.strerror or e}") from None
    try:
        return text, yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader)
    except RecursionError:
        # the parser and composer recurse once per nesting level: a file nested thousands deep
        raise error(path, None, str(path), "malformed YAML: nested too deeply") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        if mark is None and isinstance(e, yaml.reader.ReaderError):
            # a character YAML does not allow (a NUL, a control character): name its line (libyaml counts
            # the position in UTF-8 bytes)
            line = (text.encode("utf-8")[:e.position].count(b"\n") if _C_PARSER
                    else text.count("\n", 0, e.position))
            shown = text.splitlines()[line].strip() if line < len(text.splitlines()) else ""
            ch = chr(e.character) if isinstance(e.character, int) else e.character
            raise error(path, f"line {line + 1}", shown,
                        f"malformed YAML: character {ch!r} is not allowed") from None
        if mark is None:
            raise error(path, None, str(path), f"malformed YAML: {' '.join(str(e).split())}") from None
        lines = text.splitlines()
        shown = lines[mark.line].strip() if mark.line < len(lines) else ""
        problem = getattr(e, "problem", None) or e
        if "maximum nesting depth" in str(problem):  # libyaml's limit (the pure-Python parser recurses)
            problem = "nested too deeply"
        raise error(path, f"line {mark.line + 1}", shown, f"malformed YAML: {problem}") from None


class FieldReader:
    """Typed access to the fields of a parsed YAML mapping; every mistake raises ``error`` with the file,
    the field and the value.

    Accessors take the mapping, the key and the field path to report. A missing key, or an explicit
    ``null``, gives ``default``; with ``default=REQUIRED`` it is an error ("missing required field").
    """

    def __init__(self, file: str | Path | None, error: type[FileFieldError], *, max_abs: float | None = None):
        self.file = str(file) if file is not None else None
        self.error = error
        #: every number read (``number``, ``vector``, ``numbers``) must lie in [-max_abs, max_abs]
        self.max_abs = max_abs

    def _bounded(self, field: str, v: float) -> float:
        if self.max_abs is not None and abs(v) > self.max_abs:
            raise self.err(field, v, f"too large: at most {self.max_abs:g} in absolute value")
        return v

    def err(self, field: str | None, value: Any, problem: str) -> FileFieldError:
        return self.error(self.file, field, value, problem)

    def _get(self, obj: dict, key: str, field: str, default: Any) -> Any:
        v = obj.get(key)
        if v is None and default is REQUIRED:
            raise self.err(field, None, "missing required field")
        return v

    def mapping(self, obj: Any, field: str | None, allowed: set[str]) -> dict:
        """``obj`` itself, checked to be a mapping with no key outside ``allowed``."""
        if not isinstance(obj, dict):
            raise self.err(field, obj, "expected a mapping")
        for k in obj:
            if k not in allowed:
                fname = f"{field}.{k}" if field else str(k)
                raise self.err(fname, obj[k], f"unknown field (allowed: {', '.join(sorted(allowed))})")
        return obj

    def number(self, obj: dict, key: str, field: str, *, default: Any = REQUIRED, positive: bool = False,
               nonneg: bool = False, lo: float | None = None, hi: float | None = None) -> Any:
        """A finite number as float (``true`` is not a number), optionally > 0, >= 0 or in [lo, hi]."""
        v = self._get(obj, key, field, default)
        if v is None:
            return default
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.err(field, v, "expected a number")
        v = _as_float(v)
        if not math.isfinite(v):
            raise self.err(field, v, "expected a finite number")
        self._bounded(field, v)
        if positive and v <= 0:
            raise self.err(field, v, "must be positive")
        if nonneg and v < 0:
            raise self.err(field, v, "must not be negative")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            if lo is None:
                raise self.err(field, v, f"must be at most {hi:g}")
            if hi is None:
                raise self.err(field, v, f"must be at least {lo:g}")
            raise self.err(field, v, f"must be in [{lo:g}, {hi:g}]")
        return v

    def integer(self, obj: dict, key: str, field: str, *, default: Any = REQUIRED,
                minimum: int | None = None, maximum: int | None = None) -> Any:
        """An integer (``true`` and ``2.5`` are not), optionally >= ``minimum`` and <= ``maximum``."""
        v = self._get(obj, key, field, default)
        if v is None:
            return default
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.err(field, v, "expected an integer")
        if minimum is not None and v < minimum:
            raise self.err(field, v, f"must be >= {minimum}")
        if maximum is not None and v > maximum:
            raise self.err(field, v, f"must be <= {maximum}")
        return v

    def text(self, obj: dict, key: str, field: str, *, default: Any = REQUIRED,
             nonempty: bool = False) -> Any:
        """A string (stripped), optionally non-empty."""
        v = self._get(obj, key, field, default)
        if v is None:
            return default
        if not isinstance(v, str) or (nonempty and not v.strip()):
            raise self.err(field, v, "expected a non-empty string" if nonempty else "expected a string")
        return v.strip()

    def vector(self, obj: dict, key: str, field: str, n: int | tuple[int, ...], *,
               default: Any = REQUIRED) -> Any:
        """A list of ``n`` (or any of the sizes in ``n``) finite numbers, as floats."""
        v = self._get(obj, key, field, default)
        if v is None:
            return default
        return self.numbers(v, field, n)

    def numbers(self, v: Any, field: str, n: int | tuple[int, ...]) -> list[float]:
        """The value ``v`` itself, checked to be a list of ``n`` (or any of ``n``) finite numbers."""
        sizes = (n,) if isinstance(n, int) else n
        if not isinstance(v, (list, tuple)) or len(v) not in sizes:
            raise self.err(field, v, f"expected a list of {' or '.join(map(str, sizes))} numbers")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(_as_float(x)):
                raise self.err(f"{field}[{i}]", x, "expected a finite number")
            out.append(self._bounded(f"{field}[{i}]", float(x)))
        return out
