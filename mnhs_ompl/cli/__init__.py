"""The ``mnhs`` command line: argument parsing and printing only; no algorithm lives here.

Each subcommand is a module of this package with ``add_parser(subparsers)`` and ``run(args) -> int``;
it is listed in ``COMMANDS``. Heavy imports happen inside ``run`` so ``mnhs --help`` stays fast.
Errors the user caused (``MnhsError``) print one line on stderr and exit with status 2.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from mnhs_ompl.compile_notice import compile_notice
from mnhs_ompl.errors import MnhsError

COMMANDS = ["worlds", "show", "plan", "movingai", "bench", "sim", "demo"]


def _modules():
    for name in COMMANDS:
        yield importlib.import_module(f"mnhs_ompl.cli.{name}_cmd")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mnhs", description="Hierarchical MNHS path planning (OMPL, pybullet).")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for mod in _modules():
        mod.add_parser(sub)
    return p


def _exit(code: int) -> None:
    # The OMPL nanobind bindings print "nanobind: leaked N types" at interpreter shutdown; a command
    # line program should not. Skip finalisation once our output is flushed.
    sys.stdout.flush()
    sys.stderr.flush()
    if "ompl" in sys.modules or any(m.startswith("ompl.") for m in sys.modules):
        os._exit(code)
    raise SystemExit(code)


def main(argv: list[str] | None = None) -> int:
    # commands only write picture files: never open a window, whatever backend the user has configured
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with compile_notice():  # one line on stderr if a cold numba cache makes this run compile
            code = int(args.func(args) or 0)
    except MnhsError as e:
        print(f"mnhs {args.command}: error: {e}", file=sys.stderr)
        code = 2
    except KeyboardInterrupt:
        print(f"mnhs {args.command}: interrupted", file=sys.stderr)
        code = 130
    except BrokenPipeError:
        code = 0
    if argv is not None:
        return code
    _exit(code)
    return code
