"""The ``mnhs`` command line: argument parsing and printing only; no algorithm lives here.

Each subcommand is a module of this package with ``add_parser(subparsers)`` and ``run(args) -> int``;
it is listed in ``COMMANDS``. Heavy imports happen inside ``run`` so ``mnhs --help`` stays fast.
Exit status: 0 success, 1 the command ran but the plan or the drive failed, 2 bad input (``MnhsError``,
a bad option, an output path that cannot be written: one line on stderr), 3 an internal error (a bug:
one line asking for a report; the traceback with ``--debug`` or ``MNHS_DEBUG=1``), 130 interrupted.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback

from mnhs_ompl.compile_notice import compile_notice
from mnhs_ompl.errors import MnhsError

COMMANDS = ["worlds", "show", "plan", "movingai", "bench", "sim", "demo"]
#: exit status of an internal error (a bug), distinct from 1 ("ran, but the plan failed") and 2 (bad input)
INTERNAL_ERROR = 3
DEBUG_ENV = "MNHS_DEBUG"


class _Parser(argparse.ArgumentParser):
    """argparse with the one-line error of every other bad input (usage stays in ``--help``)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _modules():
    for name in COMMANDS:
        yield importlib.import_module(f"mnhs_ompl.cli.{name}_cmd")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="mnhs", description="Hierarchical MNHS path planning (OMPL, pybullet).",
                epilog="exit status: 0 success, 1 the plan or the drive failed, 2 bad input, 3 internal error")
    p.add_argument("--debug", action="store_true", help=f"print the traceback of an internal error (or set "
                   f"{DEBUG_ENV}=1)")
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


def _internal(args: argparse.Namespace, e: BaseException) -> int:
    """One line for a bug (exit 3); the traceback only when asked for."""
    if getattr(args, "debug", False) or os.environ.get(DEBUG_ENV, "") not in ("", "0"):
        traceback.print_exception(e, file=sys.stderr)
    what = " ".join(str(e).split())
    if len(what) > 200:
        what = what[:197] + "..."
    print(f"mnhs {args.command}: internal error: {type(e).__name__}: {what} (a bug: please report it with "
          f"the command line; run with --debug or {DEBUG_ENV}=1 for the traceback)",
          file=sys.stderr)
    return INTERNAL_ERROR


def main(argv: list[str] | None = None) -> int:
    # commands only write picture files: never open a window, whatever backend the user has configured
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with compile_notice():  # one line on stderr if a cold numba cache makes this run compile
            code = int(args.func(args) or 0)
    except MnhsError as e:
        # one line whatever the message holds (a library's multi-line text, a value with a newline)
        msg = " ".join(str(e).splitlines())
        print(f"mnhs {args.command}: error: {msg}", file=sys.stderr)
        code = 2
    except KeyboardInterrupt:
        print(f"mnhs {args.command}: interrupted", file=sys.stderr)
        code = 130
    except BrokenPipeError:
        code = 0
    except OSError as e:
        if e.filename is None:
            code = _internal(args, e)
        else:
            # the environment, not the input: a full disk, a read-only or vanished directory
            print(f"mnhs {args.command}: error: cannot write or read {e.filename}: {e.strerror or e}",
                  file=sys.stderr)
            code = 2
    except Exception as e:  # noqa: BLE001 - the last line of defence of a command-line program
        code = _internal(args, e)
    if argv is not None:
        return code
    _exit(code)
    return code
