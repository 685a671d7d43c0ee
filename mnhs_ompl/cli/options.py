"""Command-line options several commands share: the planner name (``mnhs_ompl.registry``) and the
HMNHS settings, whose defaults, help and validation all come from ``HMNHSParams``."""
from __future__ import annotations

import argparse

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.hierarchy import HMNHSParams
from mnhs_ompl.registry import planner_help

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
