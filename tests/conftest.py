"""Test-session settings.

The OMPL nanobind bindings print a "nanobind: leaked N types" report at interpreter shutdown (noise
from the bindings, see STACK-NOTES). It would land after pytest's summary line, which CI reads as the
closing line, so once pytest is done and its output flushed the process exits without finalisation.
"""
from __future__ import annotations

import os
import sys

_status = {"code": None}


def pytest_sessionfinish(session, exitstatus):
    _status["code"] = int(exitstatus)


def pytest_unconfigure(config):
    code = _status["code"]
    if code is None or "ompl" not in sys.modules:
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
