"""Command-line options several commands share: the planner name (``mnhs_ompl.registry``), the HMNHS
settings, whose defaults, help and validation all come from ``HMNHSParams``, the OMPL seed and the checks
of ``-o`` (made before any work, so a bad output path never costs a planning run)."""
from __future__ import annotations

import argparse
import os
from pathlib import Path

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.hierarchy import HMNHSParams
from mnhs_ompl.registry import MAX_SECONDS, SEED_MAX, SEED_MIN, planner_help

_HELP = {
    "alpha": "MNHS neurons (1 = A*)",
    "beta": "open-list points carried between generations",
    "chunk": "initial chunk size in cells",
}


def add_planner_argument(p: argparse.ArgumentParser, default: str = "hmnhs") -> None:
    p.add_argument("--planner", default=default, help=planner_help(default))


def add_hmnhs_arguments(p: argparse.ArgumentParser, **defaults: int) -> None:
    """--alpha, --beta, --chunk; their defaults are HMNHSParams' unless a command overrides one."""
    for name, what in _HELP.items():
        d = defaults.get(name, getattr(HMNHSParams, name))
        p.add_argument(f"--{name}", type=int, default=d, help=f"{what} (default {d})")


def hmnhs_params(args: argparse.Namespace, *, literal: bool = False, **fields) -> HMNHSParams:
    """The HMNHSParams of the command line; its ValueError becomes the one-line error naming the option."""
    make = HMNHSParams.paper_literal if literal else HMNHSParams
    try:
        return make(alpha=args.alpha, beta=args.beta, chunk=args.chunk, **fields)
    except ValueError as e:
        msg = str(e)
        raise MnhsError(f"--{msg}" if msg.split(" ", 1)[0] in _HELP else msg) from None


SEED_HELP = f"OMPL random seed, a whole number in {SEED_MIN}..{SEED_MAX}"


def seed_type(text: str) -> int:
    """argparse ``type=`` of ``--seed``: a whole number OMPL takes as it is."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number in {SEED_MIN}..{SEED_MAX}, got {text!r}") \
            from None
    if not SEED_MIN <= v <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"must be in {SEED_MIN}..{SEED_MAX} (OMPL's seed range), got {v}")
    return v


def _first_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _check_path_text(path: str, option: str) -> None:
    """A path the operating system can take: not empty, no NUL character (``open`` raises ValueError)."""
    if not path.strip():
        raise MnhsError(f"{option} is empty: name a path")
    if "\0" in path:
        raise MnhsError(f"{option} {path!r}: a path cannot contain a NUL character")


def check_output_file(path: str, option: str = "-o/--output", suffix: str | None = None) -> None:
    """``MnhsError`` unless ``path`` can be written as a file (with ``suffix``, e.g. ``".png"``, when
    given): not a directory, and every existing ancestor a writable directory (``a_file/x.png`` would
    fail only after the planning)."""
    _check_path_text(path, option)
    p = Path(path)
    if suffix is not None and p.suffix.lower() != suffix:
        # Path(".png").suffix is "": a hidden file without one (matplotlib would write ".png.png")
        raise MnhsError(f"{option} must name a {suffix} file, got {path!r}")
    if p.is_dir():
        raise MnhsError(f"{option} names a directory, expected a file: {path!r}")
    anc = _first_existing(p.parent if str(p.parent) else Path("."))
    if anc.exists() and not anc.is_dir():
        raise MnhsError(f"{option} {path!r}: {str(anc)!r} is a file, not a directory")
    if anc.is_dir() and not os.access(anc, os.W_OK | os.X_OK):
        raise MnhsError(f"{option} {path!r}: the directory {str(anc)!r} is not writable")


def check_output_dir(path: str, option: str = "-o/--output") -> None:
    """``MnhsError`` unless ``path`` is a directory or can be made one (no existing file in the way)."""
    _check_path_text(path, option)
    p = Path(path)
    anc = _first_existing(p)
    if anc.exists() and not anc.is_dir():
        which = "names an existing file" if anc == p else f"lies under the file {str(anc)!r}"
        raise MnhsError(f"{option} must be a directory, but {path!r} {which}")
    if anc.is_dir() and not os.access(anc, os.W_OK | os.X_OK):
        raise MnhsError(f"{option} {path!r}: the directory {str(anc)!r} is not writable")


def seconds_type(text: str) -> float:
    """argparse ``type=`` of a time limit: a finite number of seconds in (0, MAX_SECONDS]."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (0 < v <= MAX_SECONDS):  # also rejects nan and inf
        raise argparse.ArgumentTypeError(f"must be a number of seconds in (0, {MAX_SECONDS:g}], got {text}")
    return v
