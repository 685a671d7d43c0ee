"""Import pybullet without its banner: the extension writes "pybullet build time: ..." to stderr when it
is imported, a stray line in the output of every ``mnhs sim`` run. The import runs with file descriptor 2
pointed at /dev/null (C stdio flushed before it is restored); other errors of the import still raise."""
from __future__ import annotations

import ctypes
import os
import sys


def _quiet_import():
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    try:
        libc = ctypes.CDLL(None)
        saved = os.dup(2)
    except OSError:  # no libc handle or no fd 2: import as usual
        import pybullet

        return pybullet
    sys.stderr.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet

        libc.fflush(None)
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet


p = _quiet_import()
